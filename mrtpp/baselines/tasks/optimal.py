"""``optimal``: the min-max problem of equation (2) solved exactly as a MILP, for small instances.

Every robot ``k`` has its own graph: node 0 its depot, node ``j + 1`` task ``j``; arc costs
``C_rt[k, j]`` out of the depot, ``C_t`` between tasks and ``C_tr[j, k]`` back (any non-negative
matrices, asymmetric and non-metric alike). Variables: ``x[k, a, b]`` (robot ``k`` drives arc ``a -> b``,
binary), ``y[k, j]`` (robot ``k`` serves task ``j``, binary), one flow commodity per robot and task,
``g[k, m, a, b] in [0, 1]`` (robot ``k``'s way from its depot to task ``m``), the route lengths ``L[k]``
and ``z``:

    minimise z  subject to  sum_k y[k, j] = 1                                  every task j
                            sum_a x[k, a, j] = sum_b x[k, j, b] = y[k, j]         every robot k, task j
                            sum_b x[k, 0, b] = sum_a x[k, a, 0] <= 1              every robot k
                            sum_j y[k, j] <= max_tasks[k]
                            net outflow of g[k, m] = y[k, m] at the depot, -y[k, m] at task m, else 0
                            g[k, m, a, b] <= x[k, a, b]                           (no subtours)
                            L[k] = sum c[k, a, b] x[k, a, b] <= max_distance[k],   L[k] <= z
                            L[k] >= rt[k, j] y[k, j],   z >= sum_k rt[k, j] y[k, j],
                            z >= lower_bound_m(problem)

with ``rt`` the closed round trips of :mod:`mrtpp.core.bounds` (a robot serving ``j`` travels at least
``rt[k, j]``, so these rows and the bound on ``z`` are valid cuts, not restrictions). The
multi-commodity flow is the compact form of the subtour-elimination constraints: its LP relaxation is
as strong as all of them (a single-commodity flow was measured too: on the T10R2 draw below it had not
proven the optimum at 40 s, where this model proved it in 27 s). The heuristic start (the ``auction``
solver's routes, when feasible) is passed to the MILP as its first incumbent and also prunes the model
before it is built: an arc ``a -> b`` of robot
``k`` is left out when every route through it (at least ``out[k, a] + c[k, a, b] + back[b, k]`` in the
closure) is longer than the start's largest route or the robot's ``max_distance``; the start itself
survives the pruning, so the optimum is never lost.

Backends: ``gurobi`` (gurobipy; its size-limited licence refuses models above 2000 variables or
constraints: on the draws below it admits ``T = 8`` with 2 or 3 robots; ``T = 10`` with 2 is at the edge),
``highs`` (highspy), ``auto`` (gurobipy when it imports and its licence admits the model, else
HiGHS); both on one thread, with a relative gap of 0.
The solver is anytime: it stops at the search budget of its stopping rule (or the usable share of the
failure limit) and returns the best routes found, stopped by
:attr:`~mrtpp.core.outcome.StopReason.LOWER_BOUND` when the MILP proved them optimal.
``info["status"]`` is ``"optimal"`` (proven), ``"time limit"`` or
``"infeasible"`` (no solution meets ``max_tasks`` and ``max_distance``; the start's routes are returned)
or ``"too large"`` (see ``max_columns``);
``info["dual_bound_m"]`` is the MILP's bound on the optimum, never below the closure bound on ``z`` (a
valid lower bound on the largest route of any feasible solution),
``info["backend"]`` the backend that ran.

Measured here with ``backend="highs"`` and a 60 s budget, on the 2-core machine while other jobs kept
its load average at 5-12 (times are therefore inflated, perhaps 2-4x); two draws per cell (seeds 0, 1);
no ``max_distance``, ``max_tasks = 15``. "ovs": ``draw_instance`` on the built-in large map with OVS
matrices; "random": points in a 6 km square, Euclidean legs, 20% made 1.3-3x longer and 10% 0.1-0.7x as
long (asymmetric, non-metric). A time is a proof; ``>60`` stopped at the budget (gap: best largest route
over the dual bound). Each cell is ``OptimalSolver(backend="highs").solve`` under a 60 s budget on one draw
(columns x rows of the seed-0 model in brackets).

    ovs     T6R2   0.6 s, 3.8 s      [295 x 365]       random  T6R2   0.2 s, 0.2 s
            T6R3   0.7 s, 0.8 s      [294 x 415]               T6R3   0.0 s, 1.0 s
            T8R2   3.7 s, 7.5 s      [711 x 804]               T8R2   4.2 s, 3.1 s
            T8R3   3.0 s, 7.2 s      [916 x 1063]              T8R3   5.0 s, 20.4 s
            T10R2  45.5 s, 31.3 s    [1893 x 1977]             T10R2  10.2 s, 28.1 s
            T10R3  17.7 s, 24.1 s    [2335 x 2496]             T10R3  2.9 s, 32.5 s
            T12R2  >60 (1.1%), >60 (7.0%)                      T12R2  52.1 s, >60 (14.3%)
            T12R3  >60 (3.7%), 57.4 s                          T12R3  16.3 s, >60 (70.7%)
"""

from __future__ import annotations

import importlib.metadata
import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from mrtpp.methods.auction import AuctionSolver
from mrtpp.core.bounds import closure, lower_bounds
from mrtpp.core.errors import InputError
from mrtpp.core.outcome import Outcome, StopReason
from mrtpp.core.problem import Problem, Solution, evaluate
from mrtpp.core.solver import TaskSolverBase, warm_up_problem
from mrtpp.core.stopping import Deadline, StoppingRule

try:  # imported with the module, so no solve pays for it
    import gurobipy
except ImportError:  # the optional extra `gurobi`
    gurobipy = None


@dataclass(frozen=True)
class OptimalSettings:
    """Every option of the exact solver.

    Attributes
    ----------
    backend : ``"auto"``, ``"gurobi"`` or ``"highs"``.
    warm_start : start from the ``auction`` solver's routes when they are feasible.
    max_columns : larger models are not built (the flow grows as ``R T^3``; ``T = 30`` with 5 robots
        already needs about 10^5 columns): the start's routes are returned with status ``"too large"``.
    """

    backend: str = "auto"
    warm_start: bool = True
    max_columns: int = 200_000


@dataclass(frozen=True)
class _Model:
    """The MILP above with its arcs: columns ``x`` (one per kept arc), then ``f`` alike, ``y``, ``L``, ``z``.

    ``robot``, ``tail``, ``head`` name each kept arc (node 0 is the robot's depot, ``j + 1`` task ``j``).
    """

    cost: np.ndarray
    matrix: sp.csr_array
    row_lb: np.ndarray
    row_ub: np.ndarray
    col_lb: np.ndarray
    col_ub: np.ndarray
    integer: np.ndarray
    robot: np.ndarray
    tail: np.ndarray
    head: np.ndarray
    flow_arc: np.ndarray
    flow_commodity: np.ndarray
    n_robots: int
    n_tasks: int


def _arcs(problem: Problem, upper_m: float) -> tuple[np.ndarray, ...]:
    """Every arc of every robot's graph that some route within ``upper_m`` and ``max_distance`` may use."""
    R, T = problem.n_robots, problem.n_tasks
    legs = closure(problem)
    # node-indexed (T + 1) x (T + 1) costs and closure legs per robot: node 0 the depot
    cost = np.zeros((R, T + 1, T + 1))
    cost[:, 0, 1:] = problem.C_rt
    cost[:, 1:, 0] = problem.C_tr.T
    cost[:, 1:, 1:] = problem.C_t
    reach = np.zeros((R, T + 1))
    reach[:, 1:] = legs.out
    leave = np.zeros((R, T + 1))
    leave[:, 1:] = legs.back.T
    through = reach[:, :, None] + cost + leave[:, None, :]
    limit = np.minimum(problem.max_distance, upper_m)
    keep = (through <= limit[:, None, None] * (1 + 1e-9)) & ~np.eye(T + 1, dtype=bool)[None]
    robot, tail, head = np.nonzero(keep)
    return robot, tail, head, cost[robot, tail, head], legs.round_trip


def _model(problem: Problem, upper_m: float, lower_m: float, max_columns: int) -> _Model | None:
    """Build the MILP of the module docstring over the arcs kept by :func:`_arcs` (``None`` when it would
    have more than ``max_columns`` columns)."""
    R, T = problem.n_robots, problem.n_tasks
    robot, tail, head, arc_cost, round_trip = _arcs(problem, upper_m)
    E = len(robot)
    cap = np.minimum(problem.max_tasks, T).astype(np.float64)
    into, outof = head > 0, tail > 0
    task_of_head, task_of_tail = head - 1, tail - 1
    served = np.zeros((R, T), dtype=bool)  # a task some kept arc enters
    served[robot[into], task_of_head[into]] = True
    # one commodity per task m, from the depot to m, on arcs not into the depot nor out of m
    pairs = into[:, None] & (tail[:, None] != np.arange(T)[None] + 1) & served[robot]
    flow_arc, flow_commodity = np.nonzero(pairs)
    F = len(flow_arc)
    if E + F > max_columns:
        return None
    x, f = np.arange(E), E + np.arange(F)
    y = E + F + np.arange(R * T).reshape(R, T)
    L = E + F + R * T + np.arange(R)
    z = E + F + R * T + R
    n_cols = z + 1
    rows: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # (row offsets, cols, values) per block
    lbs: list[np.ndarray] = []
    ubs: list[np.ndarray] = []

    def block(row, col, value, lb, ub):
        start = sum(len(b) for b in lbs)
        rows.append((start + np.asarray(row), np.asarray(col), np.asarray(value, dtype=np.float64)))
        lbs.append(np.asarray(lb, dtype=np.float64))
        ubs.append(np.asarray(ub, dtype=np.float64))

    ones_T, ones_RT = np.ones(T), np.ones(R * T)
    # every task served once
    block(np.tile(np.arange(T), R), y.ravel(), ones_RT, ones_T, ones_T)
    # in-degree and out-degree equal y
    for side, task in ((into, task_of_head), (outof, task_of_tail)):
        block(np.r_[robot[side] * T + task[side], np.arange(R * T)], np.r_[x[side], y.ravel()],
              np.r_[np.ones(side.sum()), -ones_RT], np.zeros(R * T), np.zeros(R * T))
    # depot: out = in, at most one route
    block(np.r_[robot[~outof], robot[~into]], np.r_[x[~outof], x[~into]],
          np.r_[np.ones((~outof).sum()), -np.ones((~into).sum())], np.zeros(R), np.zeros(R))
    block(robot[~outof], x[~outof], np.ones((~outof).sum()), np.full(R, -np.inf), np.ones(R))
    # capacity
    block(np.repeat(np.arange(R), T), y.ravel(), ones_RT, np.full(R, -np.inf), cap)
    # net outflow of commodity m: y[k, m] at the depot, -y[k, m] at task m, 0 elsewhere; g <= x
    k, a, b = robot[flow_arc], tail[flow_arc], head[flow_arc]
    node_row = (k * T + flow_commodity) * (T + 1)
    ms = np.arange(R * T) % T
    block(np.r_[node_row + a, node_row + b, np.arange(R * T) * (T + 1), np.arange(R * T) * (T + 1) + ms + 1],
          np.r_[f, f, y.ravel(), y.ravel()], np.r_[np.ones(F), -np.ones(F), -ones_RT, ones_RT],
          np.zeros(R * T * (T + 1)), np.zeros(R * T * (T + 1)))
    block(np.r_[np.arange(F), np.arange(F)], np.r_[f, x[flow_arc]], np.r_[np.ones(F), -np.ones(F)],
          np.full(F, -np.inf), np.zeros(F))
    # route lengths, z above each, each above the round trip of every task it serves
    block(np.r_[robot, np.arange(R)], np.r_[x, L], np.r_[arc_cost, -np.ones(R)], np.zeros(R), np.zeros(R))
    block(np.r_[np.arange(R), np.arange(R)], np.r_[np.full(R, z), L], np.r_[np.ones(R), -np.ones(R)],
          np.zeros(R), np.full(R, np.inf))
    block(np.r_[np.arange(R * T), np.arange(R * T)], np.r_[np.repeat(L, T), y.ravel()],
          np.r_[np.ones(R * T), -round_trip.ravel()], np.zeros(R * T), np.full(R * T, np.inf))
    # z is above the round trip of each task's robot
    block(np.r_[np.arange(T), np.tile(np.arange(T), R)], np.r_[np.full(T, z), y.ravel()],
          np.r_[ones_T, -round_trip.ravel()], np.zeros(T), np.full(T, np.inf))

    row_index = np.concatenate([r for r, _, _ in rows])
    col_index = np.concatenate([c for _, c, _ in rows])
    values = np.concatenate([v for _, _, v in rows])
    row_lb, row_ub = np.concatenate(lbs), np.concatenate(ubs)
    matrix = sp.csr_array((values, (row_index, col_index)), shape=(len(row_lb), n_cols))
    col_lb = np.zeros(n_cols)
    col_lb[z] = lower_m
    col_ub = np.full(n_cols, np.inf)
    col_ub[x] = 1.0
    col_ub[f] = 1.0
    col_ub[y.ravel()] = served.ravel()
    col_ub[L] = problem.max_distance
    col_ub[z] = upper_m
    integer = np.zeros(n_cols, dtype=bool)
    integer[x] = integer[y.ravel()] = True
    cost = np.zeros(n_cols)
    cost[z] = 1.0
    return _Model(cost, matrix, row_lb, row_ub, col_lb, col_ub, integer, robot, tail, head, flow_arc, flow_commodity,
                  R, T)


def _start_vector(model: _Model, problem: Problem, routes: list[list[int]]) -> np.ndarray:
    """The MILP column values of ``routes`` (every arc they use is kept by :func:`_arcs`)."""
    R, T, E, F = model.n_robots, model.n_tasks, len(model.robot), len(model.flow_arc)
    arc_index = {(int(k), int(a), int(b)): e for e, (k, a, b) in enumerate(zip(model.robot, model.tail, model.head))}
    flow_index = {(int(e), int(m)): E + i for i, (e, m) in enumerate(zip(model.flow_arc, model.flow_commodity))}
    values = np.zeros(len(model.cost))
    lengths = evaluate(problem, Solution(routes)).distances_m
    for k, route in enumerate(routes):
        if not route:
            continue
        nodes = [0] + [j + 1 for j in route] + [0]
        arcs = [arc_index[(k, a, b)] for a, b in zip(nodes[:-1], nodes[1:])]
        values[arcs] = 1.0
        for position, e in enumerate(arcs[:-1]):  # commodity m rides every arc up to task m
            for m in route[position:]:
                values[flow_index[(e, m)]] = 1.0
        for j in route:
            values[E + F + k * T + j] = 1.0
    values[E + F + R * T: E + F + R * T + R] = lengths
    values[-1] = max(lengths.max(), model.col_lb[-1])
    return values


def _routes(model: _Model, values: np.ndarray) -> list[list[int]]:
    """Follow each robot's driven arcs from its depot."""
    E = len(model.robot)
    driven = values[:E] > 0.5
    successor = [dict() for _ in range(model.n_robots)]
    for k, a, b in zip(model.robot[driven], model.tail[driven], model.head[driven]):
        successor[int(k)][int(a)] = int(b)
    routes = []
    for k in range(model.n_robots):
        route, node = [], successor[k].get(0, 0)
        while node != 0:
            route.append(node - 1)
            node = successor[k][node]
        routes.append(route)
    return routes


@dataclass(frozen=True)
class _Outcome:
    values: np.ndarray | None
    status: str
    dual_bound_m: float
    backend: str


def _solve_highs(model: _Model, start: np.ndarray | None, time_limit_s: float, seed: int) -> _Outcome:
    import highspy
    from highspy._core import _Highs, cb

    # ``highspy.Highs()`` installs Python callbacks, which prints HiGHS's banner on stdout whatever
    # ``output_flag`` says; the core class it wraps does not
    h = _Highs()
    for option, value in (("output_flag", False), ("threads", 1), ("mip_rel_gap", 0.0), ("random_seed", seed),
                          ("time_limit", max(time_limit_s, 0.01))):
        h.setOptionValue(option, value)
    inf = highspy.kHighsInf
    n = len(model.cost)
    h.addCols(n, model.cost, model.col_lb, np.minimum(model.col_ub, inf), 0, np.zeros(0, np.int32),
              np.zeros(0, np.int32), np.zeros(0))
    integer = np.flatnonzero(model.integer).astype(np.int32)
    h.changeColsIntegrality(len(integer), integer, np.full(len(integer), 1, dtype=np.uint8))
    A = model.matrix
    h.addRows(A.shape[0], np.maximum(model.row_lb, -inf), np.minimum(model.row_ub, inf), A.nnz,
              A.indptr[:-1].astype(np.int32), A.indices.astype(np.int32), A.data)
    if start is not None:
        h.setSolution(n, np.arange(n, dtype=np.int32), start)
    # HiGHS's own time limit overran it by 60 to 75% here (0.79 s at 0.5 s, 3.5 s at 2 s on T12R3), so a
    # callback also interrupts the search at the wall-clock deadline; HiGHS still returns 0.25 to 0.6 s
    # after it (0.75 s at 0.5 s, 2.6 s at 2 s) and up to 1 s on T12R3 with two solves at a time, so at
    # budgets of a second or two this solver overruns and the harness's budget rule scores it a timeout
    stop_at = time.perf_counter() + time_limit_s

    def interrupt(kind, message, data_out, data_in, user_data):
        if time.perf_counter() >= stop_at:
            data_in.user_interrupt = True

    h.setCallback(interrupt, None)
    for kind in (cb.HighsCallbackType.kCallbackMipInterrupt, cb.HighsCallbackType.kCallbackSimplexInterrupt):
        h.startCallback(kind)
    h.run()
    status = h.getModelStatus()
    Status = highspy.HighsModelStatus
    name = {Status.kOptimal: "optimal", Status.kTimeLimit: "time limit", Status.kInterrupt: "time limit",
            Status.kInfeasible: "infeasible"}.get(
        status, h.modelStatusToString(status))
    info = h.getInfo()
    values = np.asarray(h.getSolution().col_value) if info.primal_solution_status == 2 else None
    return _Outcome(values, name, float(info.mip_dual_bound), f"highspy {importlib.metadata.version('highspy')}")


def _solve_gurobi(model: _Model, start: np.ndarray | None, time_limit_s: float, seed: int) -> _Outcome:
    gp, GRB = gurobipy, gurobipy.GRB

    equal = model.row_lb == model.row_ub
    lower = ~equal & np.isfinite(model.row_lb)
    upper = ~equal & np.isfinite(model.row_ub)
    with gp.Env(empty=True) as env:
        env.setParam("OutputFlag", 0)
        env.start()
        with gp.Model(env=env) as m:
            x = m.addMVar(len(model.cost), lb=model.col_lb, ub=model.col_ub,
                          vtype=np.where(model.integer, GRB.BINARY, GRB.CONTINUOUS))
            m.setObjective(model.cost @ x, GRB.MINIMIZE)
            for rows, sense, rhs in ((equal, "=", model.row_ub), (lower, ">", model.row_lb),
                                     (upper, "<", model.row_ub)):
                m.addMConstr(model.matrix[np.flatnonzero(rows)], x, sense, rhs[rows])
            if start is not None:
                x.Start = start
            m.Params.TimeLimit = max(time_limit_s, 0.01)
            m.Params.MIPGap = 0.0
            m.Params.Threads = 1
            m.Params.Seed = seed
            m.optimize()
            name = {GRB.OPTIMAL: "optimal", GRB.TIME_LIMIT: "time limit", GRB.INFEASIBLE: "infeasible"}.get(
                m.Status, f"status {m.Status}")
            values = np.asarray(x.X) if m.SolCount > 0 else None
            bound = float(m.ObjBound) if m.Status != GRB.INFEASIBLE else math.inf
    return _Outcome(values, name, bound, f"gurobipy {importlib.metadata.version('gurobipy')}")


def solve_milp(model: _Model, start: np.ndarray | None, *, backend: str, deadline: Deadline,
               seed: int) -> tuple[_Outcome, str | None]:
    """Run the chosen backend until ``deadline``; for ``auto`` also say why gurobipy was passed over (``None``
    if it ran). A refused Gurobi attempt spends its time from the same deadline, so HiGHS gets what is left.

    Raises
    ------
    ValueError : unknown backend.
    gurobipy.GurobiError : with ``backend="gurobi"``, whatever gurobipy raises (a licence too small, ...).
    """
    if backend == "highs":
        return _solve_highs(model, start, deadline.remaining_s(), seed), None
    if backend not in ("auto", "gurobi"):
        raise ValueError(f"unknown MILP backend {backend!r} (expected auto, gurobi or highs)")
    if backend == "gurobi":
        return _solve_gurobi(model, start, deadline.remaining_s(), seed), None
    if gurobipy is None:
        return _solve_highs(model, start, deadline.remaining_s(), seed), "gurobipy is not installed"
    try:
        return _solve_gurobi(model, start, deadline.remaining_s(), seed), None
    except gurobipy.GurobiError as error:
        return _solve_highs(model, start, deadline.remaining_s(), seed), f"gurobipy refused: {error}"


class OptimalSolver(TaskSolverBase):
    """``optimal``: the exact min-max MILP (module docstring), anytime, warm-started from ``auction``.

    Built as ``OptimalSolver(**settings)``, any field of :class:`OptimalSettings` replaced.
    """

    name = "optimal"
    anytime = True  # stopped by the search budget of its stopping rule
    profiles = {"default": OptimalSettings()}

    def __init__(self, **settings) -> None:
        super().__init__(**settings)
        if self.settings.backend not in ("auto", "gurobi", "highs"):
            raise InputError(f"{self.name}: unknown MILP backend {self.settings.backend!r} "
                             "(expected auto, gurobi or highs)")

    def warm_up(self) -> None:
        """Compile the warm start's and the bound's kernels before the clock starts."""
        tiny = warm_up_problem()
        AuctionSolver().solve(tiny)
        lower_bounds(tiny)

    def solve(self, problem: Problem, *, stop: StoppingRule, seed: int) -> Solution:
        """Solve to proven optimality, or return the best routes found when the budget ends.

        Parameters
        ----------
        problem : the instance.
        stop : the failure limit and the search budget; the search stops at the budget or at the usable
            share of the limit.
        seed : the backend's random seed.
        """
        s = self.settings
        deadline = stop.start(self.default_budget_s)
        heuristic = AuctionSolver().solve(problem).routes
        start_eval = evaluate(problem, Solution(heuristic))
        use_start = s.warm_start and start_eval.feasible
        upper_m = start_eval.max_distance_m if use_start else math.inf
        bound_m = lower_bounds(problem).best_m
        model = _model(problem, upper_m, min(bound_m, upper_m), s.max_columns)
        if model is None:
            return Solution(heuristic, {**self.params, "backend": None, "status": "too large",
                                        "dual_bound_m": bound_m, "gurobi_skipped": None,
                                        "warm_start": "auction" if use_start else None, "seed": seed})
        start = _start_vector(model, problem, heuristic) if use_start else None
        outcome, skipped = solve_milp(model, start, backend=s.backend, deadline=deadline, seed=seed)
        routes = _routes(model, outcome.values) if outcome.values is not None else heuristic
        info = {**self.params, "backend": outcome.backend, "status": outcome.status,
                "dual_bound_m": max(outcome.dual_bound_m, model.col_lb[-1]), "gurobi_skipped": skipped,
                "warm_start": "auction" if use_start else None, "columns": len(model.cost),
                "rows": model.matrix.shape[0], "milp_s": deadline.elapsed_s(), "seed": seed}
        ended = {"optimal": StopReason.LOWER_BOUND, "time limit": deadline.reason}.get(outcome.status)
        return Solution(routes, info, Outcome(ended))
