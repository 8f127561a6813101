"""The MRTPP problem of Section III, its solutions, and the one evaluator every solver is judged by.

A :class:`Problem` holds robot depots, task points, the three cost matrices (metres) and the limits of
equation (2): at most ``max_tasks`` tasks and ``max_distance`` metres per robot. A :class:`Solution` is
only routes; :func:`evaluate` recomputes every distance from the matrices (depot, tasks in order, back
to the robot's own depot) and :func:`validate` lists every violated constraint. No solver's own
distance claim is ever reported; :func:`load_solution` reads a written solution back as routes only.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from numbers import Integral, Real
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from mrtpp.core.errors import InputError, shown
from mrtpp.core.outcome import Outcome

PROBLEM_FORMAT = "mrtpp-problem/1"
SOLUTION_FORMAT = "mrtpp-solution/1"

_REQUIRED_KEYS = ("format", "name", "robots", "tasks", "max_tasks", "max_distance", "discount", "distance_unit")
_OPTIONAL_KEYS = ("costs", "map", "expected")
_COST_KEYS = {"robot_task": "C_rt", "task_task": "C_t", "task_robot": "C_tr"}
_INT64_END = 2.0 ** 63
_SOLUTION_REQUIRED_KEYS = ("format", "routes")
_SOLUTION_RECORDED_KEYS = ("solver", "problem", "distances", "max_distance", "total_distance", "feasible",
                           "violations", "solve_time_s", "lower_bound_m", "info")


def _frozen(array: np.ndarray) -> np.ndarray:
    """A read-only view of ``array`` (no copy of a contiguous float64 matrix: T5000's task matrix is 200 MB)."""
    view = np.ascontiguousarray(array).view()
    view.flags.writeable = False
    return view


@dataclass(frozen=True, eq=False)
class Problem:
    """One MRTPP instance with its cost matrices (Section III, equation (2)).

    Attributes
    ----------
    name : str
    robots : (R, 2) float64, depot positions in metres.
    tasks : (T, 2) float64, task positions in metres.
    C_rt : (R, T) float64, path length from depot ``i`` to task ``j`` in metres.
    C_t : (T, T) float64, path length from task ``j`` to task ``k`` in metres.
    C_tr : (T, R) float64, path length from task ``j`` back to depot ``i`` in metres.
    max_tasks : (R,) int64, task capacity ``L_max`` of each robot.
    max_distance : (R,) float64, travel limit ``D_max`` of each robot in metres (``inf`` = none).
    discount : float, the distance discount ``lambda`` of equation (1), in (0, 1).
    distance_unit : float, metres per unit of the exponent in ``lambda ** (d / distance_unit)``.
    map : str or None, the map the matrices were built on.

    Arrays are read-only. Build instances with :meth:`from_matrices` or :func:`load_problem`.
    """

    name: str
    robots: np.ndarray
    tasks: np.ndarray
    C_rt: np.ndarray
    C_t: np.ndarray
    C_tr: np.ndarray
    max_tasks: np.ndarray
    max_distance: np.ndarray
    discount: float
    distance_unit: float
    map: str | None = None

    @property
    def n_robots(self) -> int:
        """Number of robots ``R``."""
        return int(self.robots.shape[0])

    @property
    def n_tasks(self) -> int:
        """Number of tasks ``T``."""
        return int(self.tasks.shape[0])

    @classmethod
    def from_matrices(cls, name: str, robots, tasks, C_rt, C_t, C_tr, *, max_tasks=15, max_distance=15000.0,
                      discount: float = 0.95, distance_unit: float = 1000.0, map: str | None = None,
                      source: str = "problem") -> "Problem":
        """Build and validate a problem from points and matrices (all lengths in metres).

        Parameters
        ----------
        name : problem name.
        robots, tasks : ``(R, 2)`` and ``(T, 2)`` points.
        C_rt, C_t, C_tr : ``(R, T)``, ``(T, T)`` and ``(T, R)`` path lengths, finite and non-negative; float64
            arrays are shared, not copied (read-only views), so leave them unchanged afterwards.
        max_tasks : a positive integer or one per robot.
        max_distance : a positive length, ``None`` / ``inf`` for no limit, or one per robot.
        discount : ``lambda`` in (0, 1).
        distance_unit : positive length; bids are ``lambda ** (d / distance_unit)``.
        map : optional map name.
        source : names the input in error messages.

        Raises
        ------
        InputError
            One line naming ``source`` and the offending item.
        """
        robot_xy = _points(robots, source, "robots", minimum=1)
        task_xy = _points(tasks, source, "tasks", minimum=1)
        n_robots, n_tasks = len(robot_xy), len(task_xy)
        matrices = {}
        for key, attr in _COST_KEYS.items():
            shape = {"robot_task": (n_robots, n_tasks), "task_task": (n_tasks, n_tasks),
                     "task_robot": (n_tasks, n_robots)}[key]
            value = {"C_rt": C_rt, "C_t": C_t, "C_tr": C_tr}[attr]
            matrices[attr] = _matrix(value, shape, source, f"costs.{key}")
        capacity = _per_robot_ints(max_tasks, n_robots, source, "max_tasks")
        if int(capacity.sum()) < n_tasks:
            raise InputError(f"{source}: max_tasks: the robots can take {int(capacity.sum())} tasks in total, "
                             f"fewer than the {n_tasks} tasks")
        limit = _per_robot_lengths(max_distance, n_robots, source, "max_distance")
        discount_value = _scalar(discount, source, "discount")
        if not 0.0 < discount_value < 1.0:
            raise InputError(f"{source}: discount: expected a number in (0, 1), got {shown(discount)}")
        unit = _scalar(distance_unit, source, "distance_unit")
        if not (math.isfinite(unit) and unit > 0.0):
            raise InputError(f"{source}: distance_unit: expected a positive length, got {shown(distance_unit)}")
        if not isinstance(name, str):
            raise InputError(f"{source}: name: expected a string, got {shown(name)}")
        if map is not None and not isinstance(map, str):
            raise InputError(f"{source}: map: expected a map name or null, got {shown(map)}")
        return cls(name, _frozen(robot_xy), _frozen(task_xy), _frozen(matrices["C_rt"]), _frozen(matrices["C_t"]),
                   _frozen(matrices["C_tr"]), _frozen(capacity), _frozen(limit), discount_value, unit, map)


@dataclass(frozen=True)
class Solution:
    """Routes only: ``routes[i]`` is robot ``i``'s task ids in visiting order.

    ``outcome`` says how the solve ended (:class:`~mrtpp.core.outcome.Outcome`: why its search stopped,
    whether it converged, a budget note); ``info`` carries the solver's own figures (iterations,
    settings), never distances: those come from :func:`evaluate`.
    """

    routes: list[list[int]]
    info: dict = field(default_factory=dict)
    outcome: Outcome = Outcome()

    def recorded_info(self) -> dict:
        """``info`` with the outcome's fields (:meth:`~mrtpp.core.outcome.Outcome.as_info`), as the results
        store and the solution document keep it."""
        return {**self.info, **self.outcome.as_info()}


@dataclass(frozen=True)
class Evaluation:
    """What :func:`evaluate` recomputes from the matrices.

    Attributes
    ----------
    distances_m : (R,) float64, depot -> tasks -> own depot per robot (0 for an empty route, NaN for a
        route with an unknown task id).
    max_distance_m : the largest robot distance (the objective of equation (2)).
    total_distance_m : the sum over robots.
    violations : every violated constraint, as one-line messages (see :func:`validate`).
    feasible : no violations.
    complete : one route per robot and every task visited exactly once (only the limits ``max_tasks``
        and ``max_distance`` may be violated); the distances of an incomplete solution do not compare.
    """

    distances_m: np.ndarray
    max_distance_m: float
    total_distance_m: float
    violations: list[str]
    feasible: bool
    complete: bool


def _task_id(value: Any, n_tasks: int) -> int | None:
    """The task id ``value`` stands for, or ``None`` when it is not a valid id."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Integral):
        return None
    task = int(value)
    return task if 0 <= task < n_tasks else None


def _route_length_m(problem: Problem, robot: int, route: Sequence[Any]) -> float:
    if len(route) == 0:
        return 0.0
    ids = [_task_id(task, problem.n_tasks) for task in route]
    if any(task is None for task in ids):
        return math.nan
    length = problem.C_rt[robot, ids[0]]
    for here, there in zip(ids[:-1], ids[1:]):
        length += problem.C_t[here, there]
    return float(length + problem.C_tr[ids[-1], robot])


def _distances_m(problem: Problem, routes: Sequence[Sequence[Any]]) -> np.ndarray:
    distances = np.zeros(problem.n_robots)
    for robot, route in enumerate(routes[: problem.n_robots]):
        distances[robot] = _route_length_m(problem, robot, route)
    return distances


def validate(problem: Problem, solution: Solution) -> list[str]:
    """Every violated constraint of equation (2), one message each.

    Checks: the number of routes equals the number of robots; every id is a known task; every task is
    visited exactly once (missing and repeated tasks); no robot has more than its ``max_tasks``; no
    robot travels more than its ``max_distance`` (the paper's soft limit, still reported).
    """
    routes = solution.routes
    violations: list[str] = []
    if len(routes) != problem.n_robots:
        violations.append(f"{len(routes)} routes for {problem.n_robots} robots")
    visits = np.zeros(problem.n_tasks, dtype=np.int64)
    for robot, route in enumerate(routes):
        for task in route:
            task_id = _task_id(task, problem.n_tasks)
            if task_id is None:
                violations.append(f"robot {robot}: unknown task id {task!r}")
            else:
                visits[task_id] += 1
    for task in np.flatnonzero(visits == 0):
        violations.append(f"task {task} is not visited")
    for task in np.flatnonzero(visits > 1):
        violations.append(f"task {task} is visited {visits[task]} times")
    distances = _distances_m(problem, routes)
    for robot, route in enumerate(routes[: problem.n_robots]):
        if len(route) > problem.max_tasks[robot]:
            violations.append(f"robot {robot}: {len(route)} tasks, more than max_tasks {problem.max_tasks[robot]}")
        if distances[robot] > problem.max_distance[robot]:
            violations.append(f"robot {robot}: {distances[robot]:.2f} m, over max_distance "
                              f"{problem.max_distance[robot]:.2f} m")
    return violations


def evaluate(problem: Problem, solution: Solution) -> Evaluation:
    """Recompute every robot's distance from the matrices and check every constraint.

    Robot ``i`` travels ``C_rt[i, p0] + sum C_t[p_k, p_k+1] + C_tr[p_last, i]`` (0 for an empty route).
    Robots without a route count as empty; extra routes are reported by :func:`validate` only.
    """
    distances = _distances_m(problem, solution.routes)
    violations = validate(problem, solution)
    ids = [_task_id(task, problem.n_tasks) for route in solution.routes for task in route]
    complete = (len(solution.routes) == problem.n_robots and None not in ids
                and sorted(ids) == list(range(problem.n_tasks)))
    return Evaluation(distances, float(distances.max()), float(distances.sum()), violations, not violations,
                      complete)


def _scalar(value: Any, source: str, item: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real):
        raise InputError(f"{source}: {item}: expected a number, got {shown(value)}")
    try:
        return float(value)
    except OverflowError:
        raise InputError(f"{source}: {item}: expected a number, got an integer beyond the float range") from None


def _numbers(value: Any) -> np.ndarray | None:
    """``value`` as a float64 array if it is a rectangular nest of numbers (no strings, booleans, nulls)."""
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):
        return None
    if array.dtype.kind not in "iuf":
        return None
    return array.astype(np.float64, copy=False)  # a float64 matrix is used as given, not copied


def _points(value: Any, source: str, item: str, minimum: int) -> np.ndarray:
    points = _numbers(value)
    if points is None or points.ndim != 2 or points.shape[1] != 2:
        raise InputError(f"{source}: {item}: expected a list of [x, y] points")
    if len(points) < minimum:
        raise InputError(f"{source}: {item}: expected at least {minimum} point")
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if len(bad):
        raise InputError(f"{source}: {item}[{bad[0]}] is not a finite point")
    return points


def _matrix(value: Any, shape: tuple[int, int], source: str, item: str) -> np.ndarray:
    matrix = _numbers(value)
    if matrix is None:
        raise InputError(f"{source}: {item}: expected a {shape[0]} x {shape[1]} matrix of numbers")
    if matrix.shape != shape:
        got = " x ".join(str(n) for n in matrix.shape) or "a scalar"
        raise InputError(f"{source}: {item}: expected shape {shape[0]} x {shape[1]}, got {got}")
    bad = np.argwhere(~np.isfinite(matrix))
    if len(bad):
        row, col = bad[0]
        raise InputError(f"{source}: {item}[{row}][{col}] = {matrix[row, col]} is not finite")
    bad = np.argwhere(matrix < 0.0)
    if len(bad):
        row, col = bad[0]
        raise InputError(f"{source}: {item}[{row}][{col}] = {matrix[row, col]} is negative")
    return matrix


def _per_robot(value: Any, n_robots: int, source: str, item: str) -> list:
    if isinstance(value, (list, tuple, np.ndarray)):
        values = list(value)
        if len(values) != n_robots:
            raise InputError(f"{source}: {item}: expected one value per robot ({n_robots}), got {len(values)}")
        return values
    return [value] * n_robots


def _per_robot_ints(value: Any, n_robots: int, source: str, item: str) -> np.ndarray:
    out = np.empty(n_robots, dtype=np.int64)
    for robot, entry in enumerate(_per_robot(value, n_robots, source, item)):
        number = _scalar(entry, source, item)
        if not (math.isfinite(number) and number == int(number) and 1 <= number < _INT64_END):
            raise InputError(f"{source}: {item}: expected a positive integer below 2**63, got {shown(entry)}")
        out[robot] = int(number)
    return out


def _per_robot_lengths(value: Any, n_robots: int, source: str, item: str) -> np.ndarray:
    out = np.empty(n_robots, dtype=np.float64)
    for robot, entry in enumerate(_per_robot(value, n_robots, source, item)):
        number = math.inf if entry is None else _scalar(entry, source, item)
        if math.isnan(number) or number <= 0.0:
            raise InputError(f"{source}: {item}: expected a positive length or null, got {shown(entry)}")
        out[robot] = number
    return out


def problem_from_dict(data: Any, source: str, costs: Mapping[str, Any] | None = None) -> Problem:
    """Build a :class:`Problem` from a parsed ``mrtpp-problem/1`` document.

    Parameters
    ----------
    data : the parsed JSON document.
    source : names the input in error messages (usually the file path).
    costs : matrices built elsewhere (``{"robot_task", "task_task", "task_robot"}``, metres) for a
        document that gives ``map`` but no ``costs``; ignored when the document has its own.

    Raises
    ------
    InputError
        One line naming ``source`` and the item: wrong format, unknown or missing keys, bad values.
    """
    if not isinstance(data, dict):
        raise InputError(f"{source}: expected a JSON object")
    if data.get("format") != PROBLEM_FORMAT:
        raise InputError(f"{source}: format: expected '{PROBLEM_FORMAT}', got {shown(data.get('format'))}")
    unknown = sorted(set(data) - set(_REQUIRED_KEYS) - set(_OPTIONAL_KEYS))
    if unknown:
        raise InputError(f"{source}: unknown key {', '.join(repr(k) for k in unknown)}")
    missing = [key for key in _REQUIRED_KEYS if key not in data]
    if missing:
        raise InputError(f"{source}: missing key {', '.join(repr(k) for k in missing)}")
    matrices = data.get("costs", costs)
    if matrices is None:
        if data.get("map") is not None:
            raise InputError(f"{source}: costs: absent; build the matrices for map {shown(data['map'])} "
                             f"with `mrtpp matrix`")
        raise InputError(f"{source}: missing key 'costs' (or a 'map' to build them on)")
    if not isinstance(matrices, Mapping):
        raise InputError(f"{source}: costs: expected an object with {', '.join(_COST_KEYS)}")
    unknown = sorted(set(matrices) - set(_COST_KEYS))
    if unknown:
        raise InputError(f"{source}: costs: unknown key {', '.join(repr(k) for k in unknown)}")
    missing = [key for key in _COST_KEYS if key not in matrices]
    if missing:
        raise InputError(f"{source}: costs: missing key {', '.join(repr(k) for k in missing)}")
    return Problem.from_matrices(
        data["name"], data["robots"], data["tasks"], matrices["robot_task"], matrices["task_task"],
        matrices["task_robot"], max_tasks=data["max_tasks"], max_distance=data["max_distance"],
        discount=data["discount"], distance_unit=data["distance_unit"], map=data.get("map"), source=source)


def load_problem(path: str | Path) -> Problem:
    """Read an ``mrtpp-problem/1`` file (see :func:`problem_from_dict`; the ``expected`` key is ignored).

    Raises
    ------
    InputError
        One line naming the file and the item, for unreadable files and malformed JSON too.
    """
    return problem_from_dict(_read_json(path), str(path))


def _read_json(path: str | Path) -> Any:
    """The decoded JSON document in a file; :class:`InputError` naming the file when there is none."""
    try:
        text = Path(path).read_text()
    except OSError as err:
        raise InputError(f"{path}: cannot read ({err.strerror or err})") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(f"{path}: malformed JSON at line {err.lineno} column {err.colno}: {err.msg}") from None
    except RecursionError:
        raise InputError(f"{path}: malformed JSON (nested too deeply to decode)") from None
    except ValueError as err:  # an integer of more digits than Python converts
        raise InputError(f"{path}: malformed JSON ({err})") from None


def _per_robot_json(values: np.ndarray, convert) -> Any:
    items = [convert(v) for v in values]
    return items[0] if all(item == items[0] for item in items) else items


def problem_to_dict(problem: Problem) -> dict:
    """The ``mrtpp-problem/1`` document of ``problem`` (per-robot limits collapse to one value if equal)."""
    document = {
        "format": PROBLEM_FORMAT, "name": problem.name,
        "robots": problem.robots.tolist(), "tasks": problem.tasks.tolist(),
        "max_tasks": _per_robot_json(problem.max_tasks, int),
        "max_distance": _per_robot_json(problem.max_distance, lambda v: float(v) if math.isfinite(v) else None),
        "discount": problem.discount, "distance_unit": problem.distance_unit,
        "costs": {"robot_task": problem.C_rt.tolist(), "task_task": problem.C_t.tolist(),
                  "task_robot": problem.C_tr.tolist()},
    }
    if problem.map is not None:
        document["map"] = problem.map
    return document


def _json_number(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def solution_document(problem: Problem, solution: Solution, *, solver: str, solve_time_s: float,
                      lower_bound_m: float | None = None) -> dict:
    """The ``mrtpp-solution/1`` document: routes and everything :func:`evaluate` recomputes from them.

    ``max_distance`` / ``total_distance`` are the largest and summed robot distances in metres;
    ``solve_time_s`` is the solver call alone; ``lower_bound_m``, when given, the problem's lower bound
    on the largest route (:func:`mrtpp.core.bounds.lower_bound_m`). Non-finite distances are written as ``null``.
    """
    evaluation = evaluate(problem, solution)
    bound = {} if lower_bound_m is None else {"lower_bound_m": _json_number(lower_bound_m)}
    return {**bound,
        "format": SOLUTION_FORMAT, "solver": solver, "problem": problem.name,
        "routes": [[int(task) for task in route] for route in solution.routes],
        "distances": [_json_number(d) for d in evaluation.distances_m],
        "max_distance": _json_number(evaluation.max_distance_m),
        "total_distance": _json_number(evaluation.total_distance_m),
        "feasible": evaluation.feasible, "violations": evaluation.violations,
        "solve_time_s": float(solve_time_s), "info": solution.recorded_info(),
    }


def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


_RECORDED_TYPES = {
    "solver": (lambda v: isinstance(v, str), "a string"),
    "problem": (lambda v: isinstance(v, str), "a string"),
    "distances": (lambda v: isinstance(v, list) and all(d is None or _is_real(d) for d in v),
                  "a list of lengths or nulls"),
    "max_distance": (lambda v: v is None or _is_real(v), "a length or null"),
    "total_distance": (lambda v: v is None or _is_real(v), "a length or null"),
    "feasible": (lambda v: isinstance(v, bool), "true or false"),
    "violations": (lambda v: isinstance(v, list) and all(isinstance(m, str) for m in v), "a list of strings"),
    "solve_time_s": (lambda v: _is_real(v) and 0 <= v < math.inf, "a finite non-negative time in seconds"),
    "lower_bound_m": (lambda v: v is None or _is_real(v), "a length or null"),
    "info": (lambda v: isinstance(v, dict), "a JSON object"),
}


def _routes(value: Any, source: str) -> list[list[int]]:
    if not isinstance(value, list):
        raise InputError(f"{source}: routes: expected a list of routes, one list of task ids per robot")
    for robot, route in enumerate(value):
        if not isinstance(route, list):
            raise InputError(f"{source}: routes[{robot}]: expected a list of task ids, got {shown(route)}")
        for position, task in enumerate(route):
            if isinstance(task, bool) or not isinstance(task, int) or task < 0:
                raise InputError(f"{source}: routes[{robot}][{position}]: expected a non-negative integer "
                                 f"task id, got {shown(task)}")
    return [list(route) for route in value]


def solution_from_dict(data: Any, source: str, problem: Problem | None = None) -> Solution:
    """Build a :class:`Solution` from a parsed ``mrtpp-solution/1`` document (see :func:`solution_document`).

    Only ``format`` and ``routes`` are required. The figures the document records (distances,
    feasibility, violations, solve time) are checked for their type and otherwise ignored:
    :func:`evaluate` recomputes them. The loader checks structure only; whether the routes are feasible
    (every task once, the limits of equation (2)) is for :func:`evaluate`.

    Parameters
    ----------
    data : the parsed JSON document.
    source : names the input in error messages (usually the file path).
    problem : when given, the routes must be one per robot and name only its tasks.

    Raises
    ------
    InputError
        One line naming ``source`` and the item: wrong format, unknown or missing keys, routes that are
        not lists of non-negative integers, recorded figures of the wrong type, routes that do not fit
        ``problem``.
    """
    if not isinstance(data, dict):
        raise InputError(f"{source}: expected a JSON object")
    if data.get("format") != SOLUTION_FORMAT:
        raise InputError(f"{source}: format: expected '{SOLUTION_FORMAT}', got {shown(data.get('format'))}")
    unknown = sorted(set(data) - set(_SOLUTION_REQUIRED_KEYS) - set(_SOLUTION_RECORDED_KEYS))
    if unknown:
        raise InputError(f"{source}: unknown key {', '.join(repr(k) for k in unknown)}")
    if "routes" not in data:
        raise InputError(f"{source}: missing key 'routes'")
    for key in _SOLUTION_RECORDED_KEYS:
        is_valid, expected = _RECORDED_TYPES[key]
        if key in data and not is_valid(data[key]):
            raise InputError(f"{source}: {key}: expected {expected}")
    routes = _routes(data["routes"], source)
    if problem is not None:
        if len(routes) != problem.n_robots:
            raise InputError(f"{source}: routes: {len(routes)} routes for the {problem.n_robots} robots of "
                             f"problem {problem.name!r}")
        for robot, route in enumerate(routes):
            for position, task in enumerate(route):
                if task >= problem.n_tasks:
                    raise InputError(f"{source}: routes[{robot}][{position}]: task {task} is not one of the "
                                     f"{problem.n_tasks} tasks of problem {problem.name!r}")
    return Solution(routes, dict(data.get("info", {})))


def load_solution(path: str | Path, problem: Problem | None = None) -> Solution:
    """Read an ``mrtpp-solution/1`` file, as ``mrtpp plan --out`` writes it (see :func:`solution_from_dict`).

    Raises
    ------
    InputError
        One line naming the file and the item, for unreadable files and malformed JSON too.
    """
    return solution_from_dict(_read_json(path), str(path), problem)
