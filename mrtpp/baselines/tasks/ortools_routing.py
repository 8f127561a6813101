"""OR-Tools routing baseline of Table I (Section V), as the paper ran it and as a min-max search.

The problem becomes a multi-depot vehicle routing model: node ``j < T`` is task ``j``, node ``T + i``
is robot ``i``'s depot, where its vehicle starts and ends (``RoutingIndexManager(N, R, starts, ends)``).
Arc costs are integer metres from ``C_rt``, ``C_t`` and ``C_tr``. A depot's start-to-end arc costs 0, so
an empty route is free. A unit-demand dimension with each robot's ``max_tasks`` as capacity bounds the
route sizes.

* ``ortools`` (paper profile; docs/reference-mode.md, 'Paper profiles of the baselines'): minimise the
  total distance, PARALLEL_CHEAPEST_INSERTION, TABU_SEARCH, ``solution_limit = 100``, bounded by the
  failure limit.
  ``compat="reference"`` (setting ``truncated_km``) hands OR-Tools the costs the released adapter did:
  kilometres, truncated to integers by OR-Tools' integer callback (0 to 6 on the large map), so every
  arc under a kilometre is free and the search sees only whole kilometres. The default keeps integer
  metres. Measured on Table I trial-0 draws (largest route km / process CPU s, on this 2-core machine
  under a load of 10 to 13, so wall times were about 10x these; paper: its 10-draw means):

      instance   paper           metres         truncated km
      T100R50    13.69 /  17.9   15.11 / 1.00   15.98 /  0.27
      T150R50    14.21 /  37.5   16.00 / 5.05   18.77 / 11.6
      T200R20    17.16 /  51.8   14.55 / 0.69   19.61 / 27.0
      T200R50    14.77 /  65.6   18.44 / 1.12   18.45 /  7.35
      T300R50    15.72 / 116.4   14.91 / 1.35   19.06 / 31.4
      T500R50    17.66 / 277.8   16.62 / 1.38   18.46 / 26.7

  With the truncated costs the search runs to a local optimum instead of stopping at the solution limit:
  2 to 40 times longer on five of the six (shorter on T100R50), with routes 0 to 5.1 km longer. That
  explains part of the paper's long OR-Tools times, not its distances: those are below both columns on
  T100R50, T150R50 and T200R50 and between them elsewhere.
* ``ortools-minmax``: adds a distance dimension whose capacity is each robot's ``max_distance`` (less
  0.5 m per leg, so the real route keeps it too). The objective is the total distance, plus 1000 per
  metre of the longest route (the global span), plus 100 per metre by which each route ends above the
  lower bound :func:`mrtpp.core.bounds.search_bound_m` (a soft upper bound on every route's end). The span
  alone moves only the one longest route, and the total-distance moves it leaves are each an accepted
  solution; the excess term gives every long route a gradient towards the bound, which is what a
  min-max search needs. The first solution is this adapter's own
  :func:`~mrtpp.baselines.tasks.balanced_insertion.balanced_insertion`, read in with
  ``ReadAssignmentFromRoutes``; GUIDED_LOCAL_SEARCH follows; the search budget (10 s unless the stopping
  rule gives one) is wall time from the start of ``solve``, model building included (the search gets
  what is left of it). Should building the model outlast the budget (thousands of tasks and robots), the
  start is returned at once with a one-line ``outcome.budget_note`` instead of a search. The distance
  dimension reads its transits through a Python callback (:func:`_python_transit`), not the registered
  matrix: OR-Tools copies a matrix-held callback each time its span filter re-reads a route.

  Measured on T200R20-s1-exact at a 10 s budget (lower bound 12033 m; this 2-core machine, load 5 to 8
  from other jobs): PATH_CHEAPEST_ARC with the span alone 14028 m (the search had not finished its
  first descent); the balanced start alone 12200 m, with the span 12188 m, with the excess term too
  12034 m. Metaheuristics from that start: guided local search 12034, simulated annealing 12034, tabu
  12130, greedy descent 12149 m. Excess weight 10 / 100 / 1000: 12135 / 12034 / 12099 m; span weight
  100 instead of 1000: 12114 m. PATH_CHEAPEST_ARC with the excess term: 12748 m. Neighbour-restricted
  operators (``neighbors_ratio`` 0.1, 0.3, 0.5): 12200 m, no move accepted after the first (OR-Tools'
  filters rejected every other neighbour), so all neighbours stay in. On T500R50-s1-exact the start is
  already at the lower bound (12081 m; PATH_CHEAPEST_ARC reached 13997 m in 10 s).

OR-Tools routing has no random seed (its search is deterministic up to the time limit), so ``seed`` is
only recorded. When the search finds no solution the routes are all empty (the evaluator reports every
task unvisited) and ``info["status"]`` says why.
"""

from __future__ import annotations

import importlib.metadata
import math
import time
from functools import cache
from dataclasses import dataclass

import numpy as np
from ortools.constraint_solver import pywrapcp, routing_enums_pb2

from mrtpp.baselines.tasks.balanced_insertion import balanced_insertion
from mrtpp.core.bounds import search_bound_m
from mrtpp.core.errors import InputError
from mrtpp.core.outcome import Outcome, StopReason
from mrtpp.core.problem import Problem, Solution
from mrtpp.core.solver import COMPAT_MODES, TaskSolverBase, check_compat, warm_up_problem
from mrtpp.core.stopping import StoppingRule


@dataclass(frozen=True)
class ORToolsSettings:
    """Every option of the OR-Tools adapter (one place; profiles below).

    Attributes
    ----------
    first_solution : a ``FirstSolutionStrategy`` name, or ``"BALANCED_INSERTION"``: the routes of
        :func:`mrtpp.baselines.tasks.balanced_insertion.balanced_insertion`, read in as the first solution.
    metaheuristic : a ``LocalSearchMetaheuristic`` name.
    solution_limit : stop after this many solutions (``None``: no limit).
    minmax : add the distance dimension with a global span cost.
    span_cost_coefficient : weight of the longest route against the total distance (min-max only).
    excess_cost_coefficient : weight per metre by which each route exceeds the lower bound
        :func:`mrtpp.core.bounds.search_bound_m` (a soft upper bound on every route's end; 0 = none; min-max only).
    neighbors_ratio : local-search operators look only at this share of each node's nearest
        neighbours (``ls_operator_neighbors_ratio``; 1 = all), at least ``min_neighbors`` of them.
    truncated_km : arc costs in whole kilometres, truncated (the released adapter's); paper profile only.
    """

    first_solution: str = "PARALLEL_CHEAPEST_INSERTION"
    metaheuristic: str = "TABU_SEARCH"
    solution_limit: int | None = 100
    minmax: bool = False
    span_cost_coefficient: int = 1000
    neighbors_ratio: float = 1.0
    min_neighbors: int = 1
    excess_cost_coefficient: int = 0
    truncated_km: bool = False


PAPER = ORToolsSettings()
MINMAX = ORToolsSettings(first_solution="BALANCED_INSERTION", metaheuristic="GUIDED_LOCAL_SEARCH", solution_limit=None,
                         minmax=True, excess_cost_coefficient=100)
PROFILES = {"paper": PAPER, "minmax": MINMAX}

@cache
def ortools_backend() -> str:
    """``ortools <version>``, recorded in every solution's ``info`` (looked up once, at the first solve:
    reading package metadata takes milliseconds)."""
    return f"ortools {importlib.metadata.version('ortools')}"

READ_BACK_S = 0.02
"""Seconds kept from the budget for OR-Tools overrunning its time limit (15 to 80 ms here at load 10) and reading
the routes back (under 2 ms)."""

_STATUS = {v.number: v.name for v in routing_enums_pb2.RoutingSearchStatus.DESCRIPTOR.enum_types[0].values}


def _node_matrix(problem: Problem, truncated_km: bool = False) -> np.ndarray:
    """Integer arc costs over tasks ``0..T-1`` then depots ``T..T+R-1`` (depot to depot: 0).

    Rounded metres, or with ``truncated_km`` whole kilometres rounded down (the released adapter's).
    """
    T, R = problem.n_tasks, problem.n_robots
    integer = (lambda m: np.floor(m / 1000.0)) if truncated_km else np.rint
    cost = np.zeros((T + R, T + R), dtype=np.int64)
    cost[:T, :T] = integer(problem.C_t)
    cost[T:, :T] = integer(problem.C_rt)
    cost[:T, T:] = integer(problem.C_tr)
    np.fill_diagonal(cost, 0)
    return cost


def _integer_limit_m(limit_m: float, capacity: int, cost: np.ndarray) -> int:
    """A route limit in integer metres that the real route also meets.

    Each of the at most ``capacity + 1`` legs is rounded by at most 0.5 m, so the limit is lowered by
    that much; no limit becomes the length of the longest possible route.
    """
    if not math.isfinite(limit_m):
        return int(cost.max()) * (capacity + 1)
    return int(math.floor(limit_m - 0.5 * (capacity + 1)))


def _python_transit(manager, routing, rows: list[list[int]]):
    """The distance dimension's transit ``(from_index, to_index) -> integer metres`` as a Python callback.

    Not ``RegisterTransitMatrix``: with a span cost on the dimension, OR-Tools 9.15's path-cumul filter
    copies a matrix-held transit callback, matrix and all, each time it re-reads a route (measured at
    T5000R500: 53 s of page faults on a 2 s search; the copy costs (T + R)^2 entries per route, so it
    slows the search at every size: the perf T500R50 draw at a 10 s budget ended at 12392 m with the
    matrix, 12210 m with this callback). A Python callback is cheap to copy, though each call costs more
    than a matrix read: on the families study's few-robots-T1000R20 draws (20 routes, so few copies) the
    10 s search ends 29.94% above the best-known against 28.94% with the matrix, while the mean over its
    seven instances falls from 17.41 to 9.98%.
    """
    node_of = [manager.IndexToNode(index) for index in range(routing.Size() + routing.vehicles())]
    return lambda from_index, to_index: rows[node_of[from_index]][node_of[to_index]]


class ORToolsSolver(TaskSolverBase):
    """``ortools``: the paper's OR-Tools configuration (total distance, tabu search, 100 solutions).

    Built as ``ORToolsSolver(compat="default", **settings)``, any field of :class:`ORToolsSettings` replaced.
    """

    name = "ortools"
    compat_modes = COMPAT_MODES
    profiles = PROFILES
    profile = "paper"

    def __init__(self, compat: str = "default", **settings) -> None:
        """``compat="reference"``: the released adapter's truncated kilometre costs (the paper profile only)."""
        if check_compat(self.name, compat) == "reference":
            settings = {**settings, "truncated_km": True}
        super().__init__(**settings)
        if self.settings.truncated_km and self.settings.minmax:
            raise InputError(f"{self.name}: truncated kilometre costs (compat 'reference') are for the paper profile")

    def warm_up(self) -> None:
        """Load the construction's compiled kernel and OR-Tools' routing library on a tiny problem."""
        tiny = warm_up_problem()
        balanced_insertion(tiny)
        ORToolsSolver(solution_limit=1, metaheuristic="GREEDY_DESCENT").solve(tiny, stop=StoppingRule(1.0), seed=0)

    def solve(self, problem: Problem, *, stop: StoppingRule, seed: int) -> Solution:
        """Build the routing model, search, and read back one route per robot.

        Parameters
        ----------
        problem : the instance; its matrices are rounded to integer metres.
        stop : the failure limit and the search budget; the search stops at the budget (the min-max
            profile's own, :attr:`default_budget_s`, when the rule gives none) or at the usable share of the limit.
        seed : recorded only (OR-Tools routing has no seed).
        """
        s = self.settings
        deadline = stop.start(self.default_budget_s)
        T, R = problem.n_tasks, problem.n_robots
        depots = [T + i for i in range(R)]
        manager = pywrapcp.RoutingIndexManager(T + R, R, depots, depots)
        routing = pywrapcp.RoutingModel(manager)
        cost = _node_matrix(problem, s.truncated_km)
        rows = cost.tolist()
        arc = routing.RegisterTransitMatrix(rows)
        routing.SetArcCostEvaluatorOfAllVehicles(arc)
        demand = routing.RegisterUnaryTransitVector([1] * T + [0] * R)
        routing.AddDimensionWithVehicleCapacity(demand, 0, [int(c) for c in problem.max_tasks], True, "tasks")
        if s.minmax:
            limits = [_integer_limit_m(d, int(c), cost) for d, c in zip(problem.max_distance, problem.max_tasks)]
            transit = _python_transit(manager, routing, rows)
            routing.AddDimensionWithVehicleCapacity(routing.RegisterTransitCallback(transit), 0, limits, True,
                                                    "distance")
            distance = routing.GetDimensionOrDie("distance")
            distance.SetGlobalSpanCostCoefficient(s.span_cost_coefficient)
            if s.excess_cost_coefficient:
                floor = int(search_bound_m(problem))
                for robot in range(R):
                    distance.SetCumulVarSoftUpperBound(routing.End(robot), floor, s.excess_cost_coefficient)
        search = pywrapcp.DefaultRoutingSearchParameters()
        search.local_search_metaheuristic = getattr(routing_enums_pb2.LocalSearchMetaheuristic, s.metaheuristic)
        search.ls_operator_neighbors_ratio = s.neighbors_ratio
        search.ls_operator_min_neighbors = s.min_neighbors
        if s.solution_limit is not None:
            search.solution_limit = s.solution_limit
        start = start_routes = None
        if s.first_solution == "BALANCED_INSERTION":
            search.time_limit.FromMilliseconds(max(1, int(1000 * deadline.remaining_s())))
            routing.CloseModelWithParameters(search)
            start_routes = balanced_insertion(problem)
            # None when the routes break the model (a task placed over its robot's limit): OR-Tools builds its own
            start = routing.ReadAssignmentFromRoutes(
                [[manager.NodeToIndex(task) for task in route] for route in start_routes], True)
            if start is not None and deadline.expired():  # building the model took the budget: keep the start
                note = f"building the model took {deadline.elapsed_s():.1f} s of the search time"
                return Solution([list(route) for route in start_routes], {
                    "backend": ortools_backend(), "status": "model building", "search_s": 0.0, "start_read": True,
                    "seed": seed, "seed_used": False, **self.params}, Outcome(deadline.reason, budget_note=note))
        else:
            search.first_solution_strategy = getattr(routing_enums_pb2.FirstSolutionStrategy, s.first_solution)
        search_s = max(0.001, deadline.remaining_s() - READ_BACK_S)
        search.time_limit.FromMilliseconds(max(1, int(1000 * search_s)))
        begun = time.perf_counter()
        if start is None:
            assignment = routing.SolveWithParameters(search)
        else:
            assignment = routing.SolveFromAssignmentWithParameters(start, search)
        searched_s = time.perf_counter() - begun
        routes: list[list[int]] = [[] for _ in range(R)]
        if assignment is not None:
            for robot in range(R):
                index = assignment.Value(routing.NextVar(routing.Start(robot)))
                while not routing.IsEnd(index):
                    routes[robot].append(manager.IndexToNode(index))
                    index = assignment.Value(routing.NextVar(index))
        info = {
            "backend": ortools_backend(),
            "status": _STATUS.get(routing.status(), str(routing.status())),
            "search_s": searched_s,
            "search_limit_s": search_s,
            "start_read": start is not None,
            "seed": seed,
            "seed_used": False,
            **self.params,
        }
        ended = deadline.reason if searched_s >= 0.95 * search_s else StopReason.SEARCH_END
        return Solution(routes, info, Outcome(ended))


class ORToolsMinMaxSolver(ORToolsSolver):
    """``ortools-minmax``: distance dimension with a global span cost, guided local search, a budget."""

    name = "ortools-minmax"
    profile = "minmax"
    anytime = True  # stopped by the search budget of its stopping rule
    roles = ("improver", "busy-neighbour")
    default_budget_s = 10.0
