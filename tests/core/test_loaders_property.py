"""Property-based tests of the three file loaders: maps, problems and solutions.

Each loader starts from a valid document that random structural mutations break (a key deleted or
added, a value swapped for another JSON type, null, NaN, infinity, a huge or negative number or a string,
lists cut short, extended, reordered or nested deeper, matrices transposed, polygon vertices repeated or
moved out of place, the JSON text itself cut or corrupted). The property: the loader returns an object or
raises :class:`InputError` with a one-line message naming the input, never any other exception, and an
object it returns is equal to itself written and read back.
"""

import copy
import json
import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from mrtpp.core.bounds import lower_bound_m
from mrtpp.core.errors import InputError
from mrtpp.maps import load_map, map_from_dict, map_to_dict, save_map
from mrtpp.core.problem import (Problem, Solution, evaluate, load_problem, load_solution, problem_from_dict,
                           problem_to_dict, solution_document, solution_from_dict)

MUTATED = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
ROUND_TRIP = settings(max_examples=40, deadline=None)

MAP_DOCUMENT = {
    "format": "mrtpp-map/1", "name": "tiny", "bounds": [0.0, 0.0, 40.0, 30.0],
    "task_area": [0.0, 0.0, 36.0, 30.0], "depot_area": [37.0, 2.0, 39.0, 28.0],
    "obstacles": [
        [[4.0, 4.0], [12.0, 4.0], [12.0, 10.0], [4.0, 10.0]],
        [[16.0, 4.0], [26.0, 4.0], [26.0, 8.0], [20.0, 8.0], [20.0, 16.0], [16.0, 16.0]],
        [[6.0, 18.0], [14.0, 18.0], [10.0, 25.0]],
        [[22.0, 20.0], [30.0, 20.0], [30.0, 27.0], [28.0, 27.0], [28.0, 23.0], [24.0, 23.0], [24.0, 27.0],
         [22.0, 27.0]],
    ],
}

PROBLEM = Problem.from_matrices(
    "tiny", [[0.0, 0.0], [5.0, 0.0], [9.0, 1.0]], [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0]],
    [[2.2, 4.5, 7.0, 9.9], [4.1, 4.0, 6.1, 8.2], [8.0, 5.0, 5.1, 7.0]],
    [[0.0, 2.8, 5.7, 8.5], [2.9, 0.0, 2.8, 5.7], [5.7, 2.8, 0.0, 2.9], [8.5, 5.7, 2.8, 0.0]],
    [[2.3, 4.2, 8.1], [5.0, 4.1, 5.0], [7.1, 6.0, 5.2], [10.0, 8.1, 7.0]],
    max_tasks=[2, 3, 1], max_distance=[None, 40.0, 25.0], discount=0.9, distance_unit=10.0, map="tiny")
PROBLEM_DOCUMENT = {**problem_to_dict(PROBLEM), "expected": {"routes": [[0, 1], [2], [3]]}}
SOLUTION_DOCUMENT = solution_document(PROBLEM, Solution([[0, 1], [2, 3], []], {"rounds": 2, "seed": 1}),
                                      solver="auction", solve_time_s=0.01, lower_bound_m=lower_bound_m(PROBLEM))

ODD_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-3, 3), st.integers(-2 ** 70, 2 ** 70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([10 ** 400, -10 ** 400, 2 ** 63, -2 ** 63 - 1, 1e308, -1e308, 5e-324, -0.0]),
    st.text(max_size=4), st.builds(list), st.builds(dict), st.lists(st.integers(-2, 5), max_size=3),
    st.builds(lambda: [[0.0, 0.0], [1.0]]),
)
FIRST_NUMBER = re.compile(r"(?<=[\[ ])-?\d+(\.\d+)?(e[-+]?\d+)?(?=[,\]}])")
"""A JSON number outside strings (after ``[`` or a separator's space, before ``,``, ``]`` or ``}``)."""
KEYS = st.one_of(st.sampled_from(["colour", "", "Format", "routes", "obstacle", "costs", "expected", "info"]),
                 st.text(max_size=5))


def paths(value, here=()):
    """Every place in a JSON document, as the keys and indices leading to it (the root is ``()``)."""
    yield here
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, item in items:
        yield from paths(item, here + (key,))


def at(document, path):
    for key in path:
        document = document[key]
    return document


def put(document, path, value):
    """``document`` with the value at ``path`` replaced (the new value itself when ``path`` is the root)."""
    if not path:
        return value
    at(document, path[:-1])[path[-1]] = value
    return document


def changed_value(draw, value):
    """A new value for one place: another type, a broken number, a list cut, grown, reordered or nested."""
    options = ["odd", "string", "nest"]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        options += ["shift", "scale"]
    if isinstance(value, list):
        options += ["truncate", "extend", "repeat", "swap", "transpose"] if value else ["extend"]
    if isinstance(value, dict) and value:
        options += ["drop key"]
    kind = draw(st.sampled_from(options))
    if kind == "odd":
        return draw(ODD_VALUES)
    if kind == "string":
        return str(value) if isinstance(value, (int, float)) else json.dumps(value)
    if kind == "nest":
        return [value]
    if kind == "shift" and isinstance(value, int):
        return value + draw(st.sampled_from([-1000, -1, 1, 1000]))
    if kind == "shift":
        return value + draw(st.sampled_from([-1000.0, -1.0, -0.5, 1e-9, 0.5, 1000.0]))
    if kind == "scale" and isinstance(value, int):
        return value * draw(st.sampled_from([-1, 0, 10 ** 6, 10 ** 300]))
    if kind == "scale":
        return value * draw(st.sampled_from([-1.0, 0.0, 1e6, 1e300, math.inf]))
    if kind == "truncate":
        return value[:draw(st.integers(0, len(value) - 1))]
    if kind == "extend":
        extra = copy.deepcopy(value[-1]) if value and draw(st.booleans()) else draw(ODD_VALUES)
        return value + [extra]
    if kind == "repeat":
        index = draw(st.integers(0, len(value) - 1))
        return value[:index] + [copy.deepcopy(value[index])] + value[index:]
    if kind == "swap":
        i, j = draw(st.integers(0, len(value) - 1)), draw(st.integers(0, len(value) - 1))
        value[i], value[j] = value[j], value[i]
        return value
    if kind == "transpose":
        rows = [row for row in value if isinstance(row, list)]
        return [list(column) for column in zip(*rows)] if rows else value[::-1]
    del value[draw(st.sampled_from(sorted(value)))]
    return value


@st.composite
def mutated(draw, document):
    """A deep copy of ``document`` with one to three random structural mutations."""
    document = copy.deepcopy(document)
    for _ in range(draw(st.integers(1, 3))):
        places = list(paths(document))
        path = draw(st.sampled_from(places))
        target = at(document, path)
        action = draw(st.sampled_from(["change", "change", "delete", "add key"]))
        if action == "delete" and path:
            del at(document, path[:-1])[path[-1]]
        elif action == "add key" and isinstance(target, dict):
            target[draw(KEYS)] = draw(ODD_VALUES)
        else:
            document = put(document, path, changed_value(draw, target))
    return document


@st.composite
def file_bytes(draw, document):
    """The bytes of a file holding the document: its JSON text as is, cut, corrupted, nested or not UTF-8."""
    text = json.dumps(document)
    kind = draw(st.sampled_from(["as is", "cut", "insert", "deep", "long integer", "not UTF-8", "empty"]))
    if kind == "cut":
        text = text[:draw(st.integers(0, len(text) - 1))]
    elif kind == "insert":
        at_char = draw(st.integers(0, len(text)))
        text = text[:at_char] + draw(st.sampled_from(list('{}[],:"\\x0 -'))) + text[at_char:]
    elif kind == "deep":
        depth = draw(st.sampled_from([100, 100_000]))
        text = "[" * depth + text + "]" * depth
    elif kind == "long integer":
        text = FIRST_NUMBER.sub("1" * 5000, text, count=1)
    elif kind == "not UTF-8":
        return b"\xff\xfe" + text.encode()
    elif kind == "empty":
        text = ""
    return text.encode()


def loaded_or_rejected(load, source, *args):
    """What ``load(*args)`` returns, or ``None`` after checking its ``InputError`` is one line naming ``source``."""
    try:
        return load(*args)
    except InputError as err:
        message = str(err)
        assert message.startswith(f"{source}: ") and "\n" not in message and "\r" not in message, message
        return None


def same_problem(a: Problem, b: Problem) -> bool:
    arrays = ("robots", "tasks", "C_rt", "C_t", "C_tr", "max_tasks", "max_distance")
    scalars = ("name", "discount", "distance_unit", "map")
    return (all(np.array_equal(getattr(a, f), getattr(b, f)) for f in arrays)
            and all(getattr(a, f) == getattr(b, f) for f in scalars))


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("loaders")


def test_the_starting_documents_are_valid():
    assert len(map_from_dict(copy.deepcopy(MAP_DOCUMENT), "map.json").obstacles) == 4
    assert same_problem(problem_from_dict(copy.deepcopy(PROBLEM_DOCUMENT), "problem.json"), PROBLEM)
    assert evaluate(PROBLEM, solution_from_dict(copy.deepcopy(SOLUTION_DOCUMENT), "solution.json", PROBLEM)).feasible


# ----------------------------------------------------------------------------------------------------
# Mutated documents: an object or a one-line InputError


@MUTATED
@given(document=mutated(MAP_DOCUMENT), text=st.data())
def test_map_loader_returns_a_map_or_one_line(folder, document, text):
    pmap = loaded_or_rejected(map_from_dict, "map.json", document, "map.json")
    if pmap is not None:
        assert map_from_dict(json.loads(json.dumps(map_to_dict(pmap))), "again") == pmap
    path = folder / "map.json"
    path.write_bytes(text.draw(file_bytes(document)))
    pmap = loaded_or_rejected(load_map, str(path), path)
    if pmap is not None:
        save_map(pmap, folder / "again.json")
        assert load_map(folder / "again.json") == pmap


@MUTATED
@given(document=mutated(PROBLEM_DOCUMENT), text=st.data())
def test_problem_loader_returns_a_problem_or_one_line(folder, document, text):
    problem = loaded_or_rejected(problem_from_dict, "problem.json", document, "problem.json")
    if problem is not None:
        assert same_problem(problem_from_dict(json.loads(json.dumps(problem_to_dict(problem))), "again"), problem)
    path = folder / "problem.json"
    path.write_bytes(text.draw(file_bytes(document)))
    problem = loaded_or_rejected(load_problem, str(path), path)
    if problem is not None:
        assert same_problem(problem_from_dict(problem_to_dict(problem), "again"), problem)


@MUTATED
@given(document=mutated(SOLUTION_DOCUMENT), text=st.data(), with_problem=st.booleans())
def test_solution_loader_returns_a_solution_or_one_line(folder, document, text, with_problem):
    problem = PROBLEM if with_problem else None
    solution = loaded_or_rejected(solution_from_dict, "solution.json", document, "solution.json", problem)
    if solution is not None:
        assert all(isinstance(task, int) and task >= 0 for route in solution.routes for task in route)
        evaluation = evaluate(PROBLEM, solution)
        if problem is not None:
            again = solution_document(PROBLEM, solution, solver="x", solve_time_s=0.0)
            assert solution_from_dict(json.loads(json.dumps(again)), "again", PROBLEM).routes == solution.routes
            assert len(evaluation.distances_m) == PROBLEM.n_robots and not np.isnan(evaluation.distances_m).any()
    path = folder / "solution.json"
    path.write_bytes(text.draw(file_bytes(document)))
    loaded_or_rejected(load_solution, str(path), path, problem)


# ----------------------------------------------------------------------------------------------------
# Valid objects: written and read back equal


@st.composite
def valid_maps(draw):
    """Small maps: an obstacle (rectangle or triangle) in some cells of a grid, so none overlap."""
    columns, rows = draw(st.integers(1, 4)), draw(st.integers(1, 3))
    cell = draw(st.floats(1.0, 500.0))
    x0, y0 = draw(st.floats(-1e4, 1e4)), draw(st.floats(-1e4, 1e4))
    obstacles = []
    for index in draw(st.sets(st.integers(0, columns * rows - 1))):
        left, bottom = x0 + (index % columns) * cell, y0 + (index // columns) * cell
        a, b = draw(st.floats(0.05, 0.45)), draw(st.floats(0.55, 0.95))
        corners = [[left + a * cell, bottom + a * cell], [left + b * cell, bottom + a * cell],
                   [left + b * cell, bottom + b * cell], [left + a * cell, bottom + b * cell]]
        if draw(st.booleans()):
            del corners[draw(st.integers(0, 3))]
        obstacles.append(corners[::-1] if draw(st.booleans()) else corners)
    bounds = [x0, y0, x0 + columns * cell, y0 + rows * cell]
    document = {"format": "mrtpp-map/1", "name": draw(st.text(min_size=1, max_size=8)), "bounds": bounds,
                "obstacles": obstacles}
    if draw(st.booleans()):
        document["depot_area"] = [x0, y0, x0 + cell, y0 + cell]
    return map_from_dict(document, "drawn")


@st.composite
def valid_problems(draw):
    n_robots, n_tasks = draw(st.integers(1, 4)), draw(st.integers(1, 6))
    lengths = st.floats(0.0, 1e7)
    points = arrays(np.float64, (n_robots + n_tasks, 2), elements=st.floats(-1e6, 1e6))
    xy = draw(points)
    capacity = draw(st.lists(st.integers(1, 20), min_size=n_robots, max_size=n_robots))
    capacity[0] += max(0, n_tasks - sum(capacity))
    limits = draw(st.lists(st.one_of(st.none(), st.floats(1.0, 1e7)), min_size=n_robots, max_size=n_robots))
    return Problem.from_matrices(
        draw(st.text(max_size=8)), xy[:n_robots], xy[n_robots:],
        draw(arrays(np.float64, (n_robots, n_tasks), elements=lengths)),
        draw(arrays(np.float64, (n_tasks, n_tasks), elements=lengths)),
        draw(arrays(np.float64, (n_tasks, n_robots), elements=lengths)),
        max_tasks=capacity, max_distance=limits, discount=draw(st.floats(0.01, 0.99)),
        distance_unit=draw(st.floats(1e-3, 1e6)), map=draw(st.one_of(st.none(), st.text(max_size=8))))


JSON_VALUES = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False),
                                     st.text(max_size=6)),
                           lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner,
                                                                                        max_size=3),
                           max_leaves=8)


@ROUND_TRIP
@given(pmap=valid_maps())
def test_a_map_saved_and_loaded_is_equal(folder, pmap):
    save_map(pmap, folder / "saved-map.json")
    assert load_map(folder / "saved-map.json") == pmap


@ROUND_TRIP
@given(problem=valid_problems())
def test_a_problem_saved_and_loaded_is_equal(folder, problem):
    path = folder / "saved-problem.json"
    path.write_text(json.dumps(problem_to_dict(problem)))
    assert same_problem(load_problem(path), problem)


@ROUND_TRIP
@given(problem=valid_problems(), data=st.data())
def test_a_solution_saved_and_loaded_is_equal(folder, problem, data):
    owner = data.draw(st.lists(st.integers(0, problem.n_robots - 1), min_size=problem.n_tasks,
                               max_size=problem.n_tasks))
    order = data.draw(st.permutations(range(problem.n_tasks)))
    routes = [[task for task in order if owner[task] == robot] for robot in range(problem.n_robots)]
    solution = Solution(routes, data.draw(st.dictionaries(st.text(max_size=6), JSON_VALUES, max_size=4)))
    path = folder / "saved-solution.json"
    path.write_text(json.dumps(solution_document(problem, solution, solver="drawn", solve_time_s=0.25)))
    assert load_solution(path, problem) == solution


# ----------------------------------------------------------------------------------------------------
# Regressions: each input once raised something other than a one-line InputError


def written(folder, text: str):
    path = folder / "regression.json"
    path.write_text(text)
    return path


def changed(document: dict, key: str, value) -> dict:
    return {**copy.deepcopy(document), key: value}


def nested(value, depth: int):
    for _ in range(depth):
        value = [value]
    return value


DEEP_TEXT = "[" * 100_000 + "]" * 100_000
LONG_INTEGER_TEXT = '{"format": ' + "1" * 5000 + "}"
REGRESSIONS = {
    "map JSON nested too deeply (RecursionError)": (lambda f: load_map(written(f, DEEP_TEXT)), "nested too deeply"),
    "map JSON integer of 5000 digits (ValueError)": (lambda f: load_map(written(f, LONG_INTEGER_TEXT)), "4300 digits"),
    "problem JSON nested too deeply (RecursionError)": (lambda f: load_problem(written(f, DEEP_TEXT)),
                                                        "nested too deeply"),
    "problem JSON integer of 5000 digits (ValueError)": (lambda f: load_problem(written(f, LONG_INTEGER_TEXT)),
                                                         "4300 digits"),
    "solution JSON nested too deeply (RecursionError)": (lambda f: load_solution(written(f, DEEP_TEXT)),
                                                         "nested too deeply"),
    "map bounds beyond the float range (OverflowError)": (
        lambda f: map_from_dict(changed(MAP_DOCUMENT, "bounds", [0, 0, 10 ** 400, 30]), "m"), "non-finite"),
    "map vertex beyond the float range (OverflowError)": (
        lambda f: map_from_dict(changed(MAP_DOCUMENT, "obstacles", [[[4, 4], [10 ** 400, 4], [12, 10]]]), "m"),
        "obstacle 0 vertex 1 has a non-finite coordinate"),
    "problem capacity beyond int64 (OverflowError)": (
        lambda f: problem_from_dict(changed(PROBLEM_DOCUMENT, "max_tasks", 3e300), "p"), "max_tasks"),
    "problem number beyond the float range (OverflowError)": (
        lambda f: problem_from_dict(changed(PROBLEM_DOCUMENT, "discount", 10 ** 400), "p"), "discount"),
    "problem value nested past the recursion limit (RecursionError in repr)": (
        lambda f: problem_from_dict(changed(PROBLEM_DOCUMENT, "discount", nested(0.9, 1200)), "p"), "[[[[...]]]]"),
    "map format nested past the recursion limit (RecursionError in repr)": (
        lambda f: map_from_dict(changed(MAP_DOCUMENT, "format", nested("x", 1200)), "m"), "[[[[...]]]]"),
    "solution route nested past the recursion limit (RecursionError in repr)": (
        lambda f: solution_from_dict(changed(SOLUTION_DOCUMENT, "routes", [nested(0, 1200)]), "s"), "routes[0][0]"),
}


@pytest.mark.parametrize("case", sorted(REGRESSIONS))
def test_loader_regressions_raise_one_short_line(folder, case):
    load, item = REGRESSIONS[case]
    with pytest.raises(InputError) as caught:
        load(folder)
    message = str(caught.value)
    assert item in message and "\n" not in message and len(message) < 300, message
