"""MILP + LKH-3 baseline of Table I (Section V): a bottleneck assignment, then one TSP per robot.

Stage 1 assigns every task to a robot so that the longest depot-to-task leg is as short as possible
(the paper profile: docs/reference-mode.md, 'Paper profiles of the baselines'):

    minimise z  subject to  sum_i x[i, j] = 1           for every task j
                            sum_i C_rt[i, j] x[i, j] <= z for every task j
                            sum_j x[i, j] <= max_tasks[i] for every robot i   (capacity profile only)
                            x binary.

The per-task bottleneck row is the sum over robots of the released ``C_rt[i, j] x[i, j] <= z`` rows;
with one robot per task it says the same, in ``T`` rows instead of ``R T`` and with a tighter LP.

**Profiles.** ``milp-lkh3`` (paper profile) is the released model: no capacity row. Its objective has
many optimal assignments (only the one longest leg counts), and the routes depend entirely on which one
is taken, so the profile takes a documented one: the least total depot distance among the optimal
assignments, which without a capacity row is every task to its nearest depot (:func:`nearest_depot`).
``milp-lkh3-capacity`` adds the capacity row and takes the least total depot distance among *its*
optimal assignments (the exact ``threshold`` search below). ``formulation="milp"`` solves the model
instead and keeps whatever vertex the backend returns.

Why nearest depot. Candidates on the Table I trial-0 draws (OVS matrices, largest route in km after
stage 2; the paper's column is the mean of its 10 draws, T200R50 averaged over its two rows; measured
with this module's stage 2):

    instance  paper  HiGHS vertex  nearest  least max load  random  capacity+least  capacity+HiGHS
    T200R20   13.43     17.40       15.68       13.71        18.99      13.54          18.31
    T200R30   13.48     15.02       14.12       13.41        18.00      12.89          17.63
    T200R40   13.63     15.44       13.53       12.53        16.80      12.89          18.45
    T200R50   13.56     15.28       14.63       13.95        16.98      13.59          17.22
    T200R60   13.47     15.37       12.94       12.52        15.95      12.79          17.46
    T200R70   13.14     15.09       13.60       12.15        15.31      12.92          16.32
    T200R80   13.08     16.00       13.30       12.53        17.61      12.51          17.69
    T200R90   13.01     16.19       13.56       12.27        15.18      12.92          17.91
    T200R100  12.96     13.21       13.37       12.27        16.74      13.09          19.53
    T100R50   12.77     12.46       13.02       12.20        14.69      12.68          16.81
    T150R50   13.06     16.75       14.85       12.37        16.52      12.97          17.55
    T250R50   13.95     13.85       14.39       12.88        17.29      12.81          17.16
    T300R50   14.63     17.87       15.43       12.66        18.79      13.11          17.72
    T350R50   14.69     13.89       17.08       13.22        18.26      13.43          18.64
    T400R50   15.02     18.06       14.68       13.44        19.58      13.14          17.89
    T450R50   15.70     17.74       16.00       13.76        18.97      13.60          17.79
    T500R50   15.72     16.49       17.20       12.81        22.12      12.98            -
    mean |diff|         2.03        0.78        0.94         3.50       0.70           4.03
    km per 100 tasks    0.61        0.45        0.25         0.97       0.11           0.25
      (T150R50..T500R50; paper 0.83)

("HiGHS vertex": the uncapacitated model on HiGHS; "least max load": among the uncapacitated optima the
fewest tasks on the busiest robot, then the least total; "random": a seeded uniform optimum;
"capacity+HiGHS" was this profile before, 17.22 km at T200R50 against the paper's 13.56; its T500R50
run was not finished.) Every robot
nearest in id order instead (lowest id within ``z``) gives 37 to 78 km. Nearest depot is closest to the
paper's column among the uncapacitated choices and keeps half the paper's rise with the number of tasks,
which a capacity row removes (the capacitated profiles stay flat at 12.5 to 13.6 km). It is also what
Gurobi returns: gurobipy 14 on the released ``R T``-row model returned exactly the nearest-depot
assignment for 11 of 12 sub-problems of these draws small enough for its size-limited licence (3 to 15
robots, 100 to 250 tasks; 57% of the tasks in the twelfth). The released ``R T``-row model on HiGHS
reached its 120 s limit at T200R50 (18.30 km). The paper profile therefore does not time a MILP: its
stage 1 is ``O(R T)``, where the paper's Gurobi took part of its 0.2 to 1.0 s.

Backends (``formulation="milp"``): ``gurobi`` (gurobipy, optional extra; its size-limited licence refuses
models above 2000 variables or constraints), ``highs`` (HiGHS through ``scipy.optimize.milp``), ``auto``
(gurobipy when it imports and its licence admits the model, else HiGHS). The ``threshold`` formulation
finds the same optimum ``z`` exactly without a MILP: the smallest distinct ``C_rt`` value at which an
assignment using only legs within it exists (with the capacity row: bisection over the sorted values,
each step one bipartite matching of tasks to robot slots); among those assignments it takes the one of
least total ``C_rt``.

Stage 2 orders each robot's tasks with LKH-3: an ATSP over its depot and tasks in integer metres
(``RUNS = 1``), all robots in one child process. Routes of at most two tasks are ordered exactly by
enumeration (LKH-3 refuses fewer than 3 nodes, and two tasks have only two orders).
"""

from __future__ import annotations

import importlib.metadata
import itertools
from dataclasses import dataclass

import numpy as np
import scipy
import scipy.sparse as sp
from scipy.optimize import Bounds, LinearConstraint, linear_sum_assignment, milp
from scipy.sparse.csgraph import maximum_bipartite_matching

from mrtpp.baselines.tasks import lkh_runner
from mrtpp.core.errors import InputError
from mrtpp.core.problem import Problem, Solution
from mrtpp.core.solver import TaskSolverBase
from mrtpp.core.stopping import StoppingRule

try:  # optional extra; imported with the module so that no solve's clock pays for it (about 10 ms)
    import gurobipy
except ImportError:
    gurobipy = None


@dataclass(frozen=True)
class MILPLKH3Settings:
    """Every option of the MILP + LKH-3 adapter.

    Attributes
    ----------
    formulation : ``"threshold"`` (the exact optimum ``z``, then the least total depot distance among the
        assignments that reach it) or ``"milp"`` (the model above: whichever optimal vertex the backend
        returns).
    capacity : add the capacity row ``sum_j x[i, j] <= max_tasks[i]`` (the released model has none).
    backend : MILP solver, ``"auto"``, ``"gurobi"`` or ``"highs"`` (``formulation="milp"`` only).
    mip_rel_gap : relative MIP gap at which the MILP stops (0: proven optimum).
    tsp_runs : LKH-3 ``RUNS`` of each robot's TSP.
    """

    formulation: str = "threshold"
    capacity: bool = False
    backend: str = "auto"
    mip_rel_gap: float = 0.0
    tsp_runs: int = 1


PAPER = MILPLKH3Settings()
CAPACITY = MILPLKH3Settings(capacity=True)
PROFILES = {"paper": PAPER, "capacity": CAPACITY}


@dataclass(frozen=True)
class Assignment:
    """Stage-1 result: ``robot_of_task[j]`` (``-1`` when no assignment was found) and how it was found."""

    robot_of_task: np.ndarray
    backend: str
    status: str
    mip_gap: float | None


@dataclass(frozen=True)
class _Model:
    cost: np.ndarray
    matrix: sp.csr_array
    row_lb: np.ndarray
    row_ub: np.ndarray
    integrality: np.ndarray
    upper: np.ndarray


def _bottleneck_model(problem: Problem, capacity: bool) -> _Model:
    """The MILP above over ``x[i, j]`` (flattened ``i * T + j``) and ``z`` (last), capacity rows optional."""
    R, T = problem.n_robots, problem.n_tasks
    n = R * T
    robot = np.repeat(np.arange(R), T)
    task = np.tile(np.arange(T), R)
    assign = sp.coo_array((np.ones(n), (task, robot * T + task)), shape=(T, n + 1))
    bottleneck = sp.coo_array((np.r_[problem.C_rt.ravel(), -np.ones(T)],
                               (np.r_[task, np.arange(T)], np.r_[robot * T + task, np.full(T, n)])), shape=(T, n + 1))
    load = sp.coo_array((np.ones(n), (robot, robot * T + task)), shape=(R, n + 1))
    rows = R if capacity else 0
    matrix = sp.vstack([assign, bottleneck, load] if capacity else [assign, bottleneck]).tocsr()
    row_lb = np.r_[np.ones(T), np.full(T, -np.inf), np.full(rows, -np.inf)]
    row_ub = np.r_[np.ones(T), np.zeros(T), problem.max_tasks.astype(np.float64)[:rows]]
    cost = np.zeros(n + 1)
    cost[n] = 1.0
    integrality = np.r_[np.ones(n), 0.0]
    upper = np.r_[np.ones(n), problem.C_rt.max()]
    return _Model(cost, matrix, row_lb, row_ub, integrality, upper)


def _decode(problem: Problem, x: np.ndarray | None) -> np.ndarray:
    if x is None:
        return np.full(problem.n_tasks, -1, dtype=np.int64)
    return np.argmax(x[:-1].reshape(problem.n_robots, problem.n_tasks), axis=0).astype(np.int64)


def _solve_highs(problem: Problem, model: _Model, time_limit_s: float, mip_rel_gap: float) -> Assignment:
    result = milp(model.cost, integrality=model.integrality, bounds=Bounds(np.zeros_like(model.upper), model.upper),
                  constraints=LinearConstraint(model.matrix, model.row_lb, model.row_ub),
                  options={"time_limit": max(time_limit_s, 0.01), "mip_rel_gap": mip_rel_gap, "disp": False})
    status = {0: "optimal", 1: "time limit", 2: "infeasible"}.get(result.status, result.message)
    gap = getattr(result, "mip_gap", None)
    return Assignment(_decode(problem, result.x), f"HiGHS via scipy {scipy.__version__}", status,
                      None if gap is None else float(gap))


def _solve_gurobi(problem: Problem, model: _Model, time_limit_s: float, mip_rel_gap: float, seed: int) -> Assignment:
    if gurobipy is None:
        raise ImportError("backend 'gurobi' needs gurobipy (pip install gurobipy)")
    gp, GRB = gurobipy, gurobipy.GRB
    finite_lb = np.isfinite(model.row_lb)
    equal = finite_lb & (model.row_lb == model.row_ub)
    with gp.Env(empty=True) as env:
        env.setParam("OutputFlag", 0)
        env.start()
        with gp.Model(env=env) as m:
            vtype = np.where(model.integrality > 0, GRB.BINARY, GRB.CONTINUOUS)
            x = m.addMVar(len(model.cost), lb=0.0, ub=model.upper, vtype=vtype)
            m.setObjective(model.cost @ x, GRB.MINIMIZE)
            m.addMConstr(model.matrix[np.flatnonzero(equal)], x, "=", model.row_ub[equal])
            m.addMConstr(model.matrix[np.flatnonzero(~equal)], x, "<", model.row_ub[~equal])
            m.Params.TimeLimit = max(time_limit_s, 0.01)
            m.Params.MIPGap = mip_rel_gap
            m.Params.Seed = seed
            m.optimize()
            status = {GRB.OPTIMAL: "optimal", GRB.TIME_LIMIT: "time limit", GRB.INFEASIBLE: "infeasible"}.get(
                m.Status, f"status {m.Status}")
            solution = np.asarray(x.X) if m.SolCount > 0 else None
            gap = float(m.MIPGap) if m.SolCount > 0 else None
    return Assignment(_decode(problem, solution), f"gurobipy {importlib.metadata.version('gurobipy')}", status, gap)


def bottleneck_milp(problem: Problem, *, backend: str, time_limit_s: float, mip_rel_gap: float = 0.0,
                    seed: int = 0, capacity: bool = True) -> tuple[Assignment, str | None]:
    """Solve the stage-1 MILP with the chosen backend (with or without the capacity row).

    Returns the assignment and, for ``auto``, why gurobipy was passed over (``None`` if it ran).

    Raises
    ------
    ValueError : unknown backend.
    gurobipy.GurobiError : with ``backend="gurobi"``, whatever gurobipy raises (a licence too small, ...).
    """
    model = _bottleneck_model(problem, capacity)
    if backend == "highs":
        return _solve_highs(problem, model, time_limit_s, mip_rel_gap), None
    if backend not in ("auto", "gurobi"):
        raise ValueError(f"unknown MILP backend {backend!r} (expected auto, gurobi or highs)")
    if backend == "gurobi":
        return _solve_gurobi(problem, model, time_limit_s, mip_rel_gap, seed), None
    if gurobipy is None:
        return _solve_highs(problem, model, time_limit_s, mip_rel_gap), "gurobipy is not installed"
    try:
        return _solve_gurobi(problem, model, time_limit_s, mip_rel_gap, seed), None
    except gurobipy.GurobiError as error:
        return _solve_highs(problem, model, time_limit_s, mip_rel_gap), f"gurobipy refused: {error}"


def nearest_depot(problem: Problem) -> Assignment:
    """Every task to the robot whose depot leg ``C_rt`` is shortest (ties: the lower robot id).

    Without a capacity row this is the least-total-distance choice among the bottleneck-optimal
    assignments: the optimum ``z`` is the largest of the per-task minima, so every nearest leg is within
    it, and no other assignment has a smaller sum. ``O(R T)``.
    """
    return Assignment(np.argmin(problem.C_rt, axis=0).astype(np.int64), "nearest depot (numpy)", "optimal", 0.0)


def bottleneck_threshold(problem: Problem, capacity: bool = True) -> Assignment:
    """Exact stage 1 without a MILP: bisection on the sorted ``C_rt`` values with a matching test.

    Complexity: ``O(log(R T))`` bipartite matchings on ``T x sum(max_tasks)`` graphs, then one
    rectangular assignment problem of the same size. Without ``capacity``: :func:`nearest_depot`.
    """
    if not capacity:
        return nearest_depot(problem)
    R, T = problem.n_robots, problem.n_tasks
    capacity = np.minimum(problem.max_tasks, T)
    slot_robot = np.repeat(np.arange(R), capacity)
    legs = problem.C_rt[slot_robot].T
    values = np.unique(problem.C_rt)

    def assignable(threshold: float) -> bool:
        matched = maximum_bipartite_matching(sp.csr_array(legs <= threshold), perm_type="column")
        return bool((matched >= 0).all())

    low = int(np.searchsorted(values, problem.C_rt.min(axis=0).max()))
    high = len(values) - 1
    while low < high:
        middle = (low + high) // 2
        if assignable(values[middle]):
            high = middle
        else:
            low = middle + 1
    rows, cols = linear_sum_assignment(np.where(legs <= values[low], legs, np.inf))
    robot_of_task = np.empty(T, dtype=np.int64)
    robot_of_task[rows] = slot_robot[cols]
    return Assignment(robot_of_task, "bisection + bipartite matching (scipy)", "optimal", 0.0)


def _tsp_weights(problem: Problem, robot: int, tasks: list[int]) -> np.ndarray:
    """Integer-metre ATSP matrix over the robot's depot (node 0) and its tasks (nodes 1..k)."""
    k = len(tasks)
    weights = np.zeros((k + 1, k + 1), dtype=np.int64)
    weights[0, 1:] = np.rint(problem.C_rt[robot, tasks])
    weights[1:, 0] = np.rint(problem.C_tr[tasks, robot])
    weights[1:, 1:] = np.rint(problem.C_t[np.ix_(tasks, tasks)])
    np.fill_diagonal(weights, 0)
    return weights


def _enumerate_order(problem: Problem, robot: int, tasks: list[int]) -> list[int]:
    def length(order: tuple[int, ...]) -> float:
        legs = problem.C_rt[robot, order[0]] + problem.C_tr[order[-1], robot]
        return float(legs + sum(problem.C_t[a, b] for a, b in zip(order[:-1], order[1:])))

    return list(min(itertools.permutations(tasks), key=length))


def order_routes(problem: Problem, robot_of_task: np.ndarray, *, seed: int, runs: int,
                 timeout_s: float) -> list[list[int]]:
    """Stage 2: one LKH-3 ATSP per robot with three or more tasks, enumeration below that."""
    members = [[int(j) for j in np.flatnonzero(robot_of_task == i)] for i in range(problem.n_robots)]
    routes = [(_enumerate_order(problem, i, tasks) if 0 < len(tasks) <= 2 else []) for i, tasks in enumerate(members)]
    big = [i for i, tasks in enumerate(members) if len(tasks) > 2]
    jobs = [lkh_runner.LKHJob(f"{problem.name}-robot{i}",
                              lkh_runner.tsplib_problem(f"robot{i}", "ATSP", _tsp_weights(problem, i, members[i])),
                              {"RUNS": runs, "SEED": seed + 1, "TRACE_LEVEL": 0})
            for i in big]
    for i, tour in zip(big, lkh_runner.solve(jobs, timeout_s=timeout_s)):
        at = tour.index(1)
        rotated = tour[at:] + tour[:at]
        routes[i] = [members[i][node - 2] for node in rotated[1:]]
    return routes


class MILPLKH3Solver(TaskSolverBase):
    """``milp-lkh3`` (paper profile): bottleneck assignment without a capacity row, then LKH-3 per robot.

    Built as ``MILPLKH3Solver(**settings)``, any field of :class:`MILPLKH3Settings` replaced.
    """

    name = "milp-lkh3"
    profiles = PROFILES
    profile = "paper"

    def __init__(self, **settings) -> None:
        super().__init__(**settings)
        if self.settings.formulation not in ("milp", "threshold"):
            raise InputError(f"{self.name}: unknown formulation {self.settings.formulation!r} "
                             "(expected milp or threshold)")

    def solve(self, problem: Problem, *, stop: StoppingRule, seed: int) -> Solution:
        """Assign, then order; the MILP may use the usable share of the failure limit, LKH-3 the rest.

        Parameters
        ----------
        problem : the instance.
        stop : the failure limit (a search budget, when one is given, ends the MILP earlier).
        seed : Gurobi ``Seed``; LKH-3 ``SEED`` is ``seed + 1``.

        Raises
        ------
        lkh_runner.LKHError : an LKH-3 run failed or crashed.
        """
        s = self.settings
        deadline = stop.start()
        skipped = None
        if s.formulation == "threshold":
            assignment = bottleneck_threshold(problem, s.capacity)
        else:
            assignment, skipped = bottleneck_milp(problem, backend=s.backend, time_limit_s=deadline.remaining_s(),
                                                  mip_rel_gap=s.mip_rel_gap, seed=seed, capacity=s.capacity)
        assignment_s = deadline.elapsed_s()
        if (assignment.robot_of_task < 0).any():
            routes: list[list[int]] = [[] for _ in range(problem.n_robots)]
        else:
            routes = order_routes(problem, assignment.robot_of_task, seed=seed, runs=s.tsp_runs,
                                  timeout_s=deadline.kill_in_s())
        info = {**self.params, "milp_backend": assignment.backend, "status": assignment.status,
                "mip_gap": assignment.mip_gap, "gurobi_skipped": skipped, "assignment_s": assignment_s,
                "lkh": lkh_runner.lkh_backend(), "seed": seed}
        return Solution(routes, info)


class MILPLKH3CapacitySolver(MILPLKH3Solver):
    """``milp-lkh3-capacity``: the same with a capacity row per robot (every route within ``max_tasks``)."""

    name = "milp-lkh3-capacity"
    profile = "capacity"
