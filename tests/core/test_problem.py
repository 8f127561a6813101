"""The problem model, the one evaluator, the validator and the problem and solution readers."""

import json
import math

import numpy as np
import pytest

from mrtpp.core.bounds import lower_bound_m
from mrtpp.core.errors import InputError
from mrtpp.core.problem import (Problem, Solution, evaluate, load_problem, load_solution, problem_from_dict,
                           problem_to_dict, solution_document, solution_from_dict, validate)

# Two robots, three tasks, deliberately asymmetric so every matrix direction is checked.
C_RT = [[1.0, 2.0, 3.0],
        [4.0, 5.0, 6.0]]
C_T = [[0.0, 10.0, 20.0],
       [11.0, 0.0, 30.0],
       [21.0, 31.0, 0.0]]
C_TR = [[100.0, 400.0],
        [200.0, 500.0],
        [300.0, 600.0]]
ROBOTS = [[0.0, 0.0], [1.0, 0.0]]
TASKS = [[0.0, 1.0], [1.0, 1.0], [2.0, 1.0]]


def small(**limits) -> Problem:
    return Problem.from_matrices("small", ROBOTS, TASKS, C_RT, C_T, C_TR, **limits)


def test_evaluate_sums_depot_tasks_in_order_and_own_depot():
    evaluation = evaluate(small(), Solution([[0, 2], [1]]))
    # robot 0: depot -> 0 (1) -> 2 (20) -> depot 0 (300); robot 1: depot -> 1 (5) -> depot 1 (500)
    assert evaluation.distances_m.tolist() == [321.0, 505.0]
    assert evaluation.max_distance_m == 505.0
    assert evaluation.total_distance_m == 826.0
    assert evaluation.feasible and evaluation.violations == []


def test_evaluate_follows_the_visiting_order_and_counts_empty_routes_as_zero():
    evaluation = evaluate(small(), Solution([[2, 1, 0], []]))
    assert evaluation.distances_m.tolist() == [3.0 + 31.0 + 11.0 + 100.0, 0.0]


def test_validate_lists_every_violation():
    problem = small(max_tasks=[1, 2], max_distance=[1000.0, 100.0])
    violations = validate(problem, Solution([[0, 0, 7], [1], []]))
    assert "3 routes for 2 robots" in violations
    assert "robot 0: unknown task id 7" in violations
    assert "task 2 is not visited" in violations
    assert "task 0 is visited 2 times" in violations
    assert "robot 0: 3 tasks, more than max_tasks 1" in violations
    assert "robot 1: 505.00 m, over max_distance 100.00 m" in violations
    assert len(violations) == 6


@pytest.mark.parametrize("bad", [-1, 3, 1.0, "1", True, None])
def test_validate_rejects_ids_that_are_not_task_indices(bad):
    violations = validate(small(), Solution([[0, 2, bad], [1]]))
    assert violations == [f"robot 0: unknown task id {bad!r}"]
    assert math.isnan(evaluate(small(), Solution([[0, 2, bad], [1]])).distances_m[0])


def test_validate_accepts_numpy_integers_and_a_valid_solution():
    assert validate(small(), Solution([[np.int64(0), 2], [np.int32(1)]])) == []


def test_evaluate_reports_too_few_routes_and_treats_missing_robots_as_idle():
    evaluation = evaluate(small(), Solution([[0, 1, 2]]))
    assert evaluation.distances_m.tolist() == [1.0 + 10.0 + 30.0 + 300.0, 0.0]
    assert evaluation.violations == ["1 routes for 2 robots"]
    assert not evaluation.feasible


def test_from_matrices_broadcasts_scalars_and_keeps_lists():
    problem = small(max_tasks=[1, 2], max_distance=None)
    assert problem.max_tasks.tolist() == [1, 2]
    assert problem.max_distance.tolist() == [math.inf, math.inf]
    assert problem.n_robots == 2 and problem.n_tasks == 3
    assert small().max_tasks.tolist() == [15, 15] and small().max_distance.tolist() == [15000.0, 15000.0]
    assert not problem.C_t.flags.writeable


def test_dict_round_trip_keeps_every_field():
    problem = small(max_tasks=[2, 3], max_distance=[None, 900.0], discount=0.9, distance_unit=10.0, map="m")
    again = problem_from_dict(json.loads(json.dumps(problem_to_dict(problem))), "round-trip")
    for field in ("robots", "tasks", "C_rt", "C_t", "C_tr", "max_tasks", "max_distance"):
        assert np.array_equal(getattr(again, field), getattr(problem, field))
    assert (again.name, again.discount, again.distance_unit, again.map) == ("small", 0.9, 10.0, "m")


def test_solution_document_recomputes_distances():
    document = solution_document(small(), Solution([[0, 2], [1]], {"rounds": 3}), solver="x", solve_time_s=0.5)
    assert document == {
        "format": "mrtpp-solution/1", "solver": "x", "problem": "small", "routes": [[0, 2], [1]],
        "distances": [321.0, 505.0], "max_distance": 505.0, "total_distance": 826.0, "feasible": True,
        "violations": [], "solve_time_s": 0.5, "info": {"rounds": 3},
    }
    json.dumps(document, allow_nan=False)


def good_document() -> dict:
    return {
        "format": "mrtpp-problem/1", "name": "small", "robots": ROBOTS, "tasks": TASKS,
        "max_tasks": 2, "max_distance": 15000.0, "discount": 0.95, "distance_unit": 1000.0,
        "costs": {"robot_task": C_RT, "task_task": C_T, "task_robot": C_TR},
        "expected": {"anything": "is ignored"},
    }


def write(tmp_path, document) -> str:
    path = tmp_path / "problem.json"
    path.write_text(document if isinstance(document, str) else json.dumps(document))
    return str(path)


def test_load_problem_reads_a_good_file_and_ignores_expected(tmp_path):
    problem = load_problem(write(tmp_path, good_document()))
    assert problem.C_tr.tolist() == C_TR and problem.max_tasks.tolist() == [2, 2]


def edit(path: tuple, value):
    def change(document):
        target = document
        for key in path[:-1]:
            target = target[key]
        if value is DELETE:
            del target[path[-1]]
        else:
            target[path[-1]] = value
        return document
    return change


DELETE = object()
BAD_INPUTS = {
    "wrong format": (edit(("format",), "mrtpp-problem/2"), "format"),
    "unknown key": (edit(("colour",), "red"), "'colour'"),
    "missing key": (edit(("discount",), DELETE), "'discount'"),
    "missing costs": (edit(("costs",), DELETE), "costs"),
    "costs without a map": (edit(("costs",), DELETE), "map"),
    "unknown cost key": (edit(("costs", "task_depot"), C_TR), "costs: unknown key 'task_depot'"),
    "missing cost key": (edit(("costs", "task_robot"), DELETE), "costs: missing key 'task_robot'"),
    "wrong shape": (edit(("costs", "robot_task"), [[1.0, 2.0]] * 3), "costs.robot_task"),
    "ragged matrix": (edit(("costs", "task_task"), [[0.0, 1.0, 2.0], [1.0, 0.0], [2.0, 1.0, 0.0]]),
                      "costs.task_task"),
    "text in a matrix": (edit(("costs", "task_task"), [["0", 1.0, 2.0]] * 3), "costs.task_task"),
    "negative entry": (edit(("costs", "task_robot"), [[1.0, 2.0], [-3.0, 4.0], [5.0, 6.0]]),
                       "costs.task_robot[1][0]"),
    "NaN entry": (edit(("costs", "task_task"), [[0.0, math.nan, 1.0]] * 3), "costs.task_task[0][1]"),
    "infinite entry": (edit(("costs", "robot_task"), [[1.0, 2.0, math.inf]] * 2), "costs.robot_task[0][2]"),
    "bad point": (edit(("robots",), [[0.0, 0.0], [1.0]]), "robots"),
    "no robots": (edit(("robots",), []), "robots"),
    "too little capacity": (edit(("max_tasks",), 1), "max_tasks"),
    "too little capacity per robot": (edit(("max_tasks",), [1, 1]), "max_tasks"),
    "capacity list of the wrong length": (edit(("max_tasks",), [3]), "max_tasks"),
    "zero capacity": (edit(("max_tasks",), [0, 3]), "max_tasks"),
    "fractional capacity": (edit(("max_tasks",), 2.5), "max_tasks"),
    "boolean capacity": (edit(("max_tasks",), True), "max_tasks"),
    "negative distance limit": (edit(("max_distance",), -1.0), "max_distance"),
    "discount of one": (edit(("discount",), 1.0), "discount"),
    "discount as text": (edit(("discount",), "0.95"), "discount"),
    "zero distance unit": (edit(("distance_unit",), 0.0), "distance_unit"),
    "name not a string": (edit(("name",), 3), "name"),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_load_problem_names_file_and_item_in_one_line(tmp_path, case):
    change, item = BAD_INPUTS[case]
    document = change(good_document())
    if case == "costs without a map":
        document["map"] = "paper-large"
        item = "mrtpp matrix"
    path = write(tmp_path, document)
    with pytest.raises(InputError) as caught:
        load_problem(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: ") and item in message and "\n" not in message


@pytest.mark.parametrize("text, item", [("{not json", "malformed JSON"), ("[1, 2]", "JSON object"),
                                        ("", "malformed JSON")])
def test_load_problem_rejects_files_that_are_not_problem_objects(tmp_path, text, item):
    path = write(tmp_path, text)
    with pytest.raises(InputError, match=item) as caught:
        load_problem(path)
    assert str(caught.value).startswith(f"{path}: ")


def test_load_problem_reports_a_missing_file(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        load_problem(tmp_path / "absent.json")


def test_problem_from_dict_takes_matrices_built_elsewhere():
    document = good_document()
    costs = document.pop("costs")
    document["map"] = "paper-large"
    problem = problem_from_dict(document, "built", costs=costs)
    assert problem.C_rt.tolist() == C_RT and problem.map == "paper-large"


def test_every_fixture_loads(test_data):
    paths = sorted((test_data / "auction").glob("*.json"))
    assert len(paths) == 3
    for path in paths:
        problem = load_problem(path)
        assert problem.C_rt.shape == (problem.n_robots, problem.n_tasks)
        assert 0.0 < lower_bound_m(problem) < 15000.0


def test_evaluation_says_whether_every_task_is_visited_once():
    robots = np.array([[0.0, 0.0], [10.0, 0.0]])
    tasks = np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]])
    C_rt = np.ones((2, 3))
    C_t = np.ones((3, 3)) - np.eye(3)
    problem = Problem.from_matrices("complete", robots, tasks, C_rt, C_t, C_rt.T.copy(), max_tasks=[1, 2],
                                    max_distance=None)
    assert evaluate(problem, Solution([[0, 1], [2]])).complete  # over max_tasks, but complete
    assert not evaluate(problem, Solution([[0, 1], [2]])).feasible
    assert not evaluate(problem, Solution([[0], [2]])).complete  # task 1 left out
    assert not evaluate(problem, Solution([[0, 1], [1, 2]])).complete  # task 1 twice
    assert not evaluate(problem, Solution([[0, 1, 7], [2]])).complete  # unknown id
    assert not evaluate(problem, Solution([[0, 1, 2]])).complete  # a route missing


def solution_text(**changes) -> dict:
    document = solution_document(small(), Solution([[0, 2], [1]], {"rounds": 3}), solver="x", solve_time_s=0.5)
    document.update(changes)
    return document


def test_load_solution_reads_back_what_solution_document_writes(tmp_path):
    path = tmp_path / "solution.json"
    path.write_text(json.dumps(solution_text()))
    assert load_solution(path) == Solution([[0, 2], [1]], {"rounds": 3})
    assert load_solution(path, small()) == Solution([[0, 2], [1]], {"rounds": 3})


def test_solution_from_dict_needs_only_format_and_routes():
    document = {"format": "mrtpp-solution/1", "routes": [[], [2, 0, 1]]}
    assert solution_from_dict(document, "s.json", small()) == Solution([[], [2, 0, 1]], {})


def test_solution_loader_leaves_feasibility_to_evaluate():
    solution = solution_from_dict(solution_text(routes=[[0, 0], []]), "s.json", small())
    assert evaluate(small(), solution).violations == ["task 1 is not visited", "task 2 is not visited",
                                                      "task 0 is visited 2 times"]


def without(key: str) -> dict:
    document = solution_text()
    del document[key]
    return document


BAD_SOLUTIONS = {
    "not an object": ([[0, 2], [1]], "expected a JSON object"),
    "wrong format": (solution_text(format="mrtpp-problem/1"), "format"),
    "unknown key": (solution_text(colour="red"), "unknown key 'colour'"),
    "missing routes": (without("routes"), "missing key 'routes'"),
    "routes not a list": (solution_text(routes={"0": [0]}), "routes:"),
    "route not a list": (solution_text(routes=[[0, 2], 1]), "routes[1]"),
    "negative id": (solution_text(routes=[[0, -2], [1]]), "routes[0][1]"),
    "fractional id": (solution_text(routes=[[0, 2.0], [1]]), "routes[0][1]"),
    "id as text": (solution_text(routes=[[0, "2"], [1]]), "routes[0][1]"),
    "boolean id": (solution_text(routes=[[True, 2], [1]]), "routes[0][0]"),
    "null id": (solution_text(routes=[[0, 2], [None]]), "routes[1][0]"),
    "nested route": (solution_text(routes=[[[0, 2]], [1]]), "routes[0][0]"),
    "info not an object": (solution_text(info=[1]), "info"),
    "negative solve time": (solution_text(solve_time_s=-1.0), "solve_time_s"),
    "NaN solve time": (solution_text(solve_time_s=math.nan), "solve_time_s"),
    "feasible as text": (solution_text(feasible="yes"), "feasible"),
    "distances as text": (solution_text(distances=["321.0", 505.0]), "distances"),
    "violations not strings": (solution_text(violations=[1]), "violations"),
    "solver not a string": (solution_text(solver=None), "solver"),
}


@pytest.mark.parametrize("case", sorted(BAD_SOLUTIONS))
def test_load_solution_names_file_and_item_in_one_line(tmp_path, case):
    document, item = BAD_SOLUTIONS[case]
    path = tmp_path / "solution.json"
    path.write_text(json.dumps(document))
    with pytest.raises(InputError) as caught:
        load_solution(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: ") and item in message and "\n" not in message


@pytest.mark.parametrize("routes, item", [([[0, 1, 2]], "1 routes for the 2 robots"),
                                          ([[0, 2], [1], []], "3 routes for the 2 robots"),
                                          ([[0, 3], [1]], "routes[0][1]: task 3 is not one of the 3 tasks")])
def test_solution_must_fit_the_problem_it_is_loaded_for(routes, item):
    document = solution_text(routes=routes)
    assert solution_from_dict(document, "s.json").routes == routes
    with pytest.raises(InputError, match=item.replace("[", r"\[").replace("]", r"\]")):
        solution_from_dict(document, "s.json", small())


@pytest.mark.parametrize("text, item", [("{not json", "malformed JSON"), ("", "malformed JSON")])
def test_load_solution_rejects_malformed_json(tmp_path, text, item):
    path = tmp_path / "solution.json"
    path.write_text(text)
    with pytest.raises(InputError, match=item):
        load_solution(path)


def test_load_solution_reports_unreadable_files(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        load_solution(tmp_path / "absent.json")
    (tmp_path / "binary.json").write_bytes(b"\xff\xfe{")
    with pytest.raises(InputError, match="not a text file"):
        load_solution(tmp_path / "binary.json")
