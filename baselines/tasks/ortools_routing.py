"""OR-Tools routing baseline of Table I (Section V), as the paper ran it and as a min-max search.

The problem becomes a multi-depot vehicle routing model: node ``j < T`` is task ``j``, node ``T + i``
is robot ``i``'s depot, where its vehicle starts and ends (``RoutingIndexManager(N, R, starts, ends)``).
Arc costs are integer metres from ``C_rt``, ``C_t`` and ``C_tr`` (the released code passed kilometres
as floats, which OR-Tools truncated to 0..6). A depot's start-to-end arc costs 0, so an empty route is
free. A unit-demand dimension with each robot's ``max_tasks`` as capacity bounds the route sizes.

* ``ortools`` (paper profile, reference-behaviour section 5): minimise the total distance,
  PARALLEL_CHEAPEST_INSERTION, TABU_SEARCH, ``solution_limit = 100``, bounded by the failure limit.
* ``ortools-minmax``: adds a distance dimension whose capacity is each robot's ``max_distance`` (less
  0.5 m per leg, so the real route keeps it too) and a global span cost of weight 1000 per metre of the
  longest route, so it dominates the total; PATH_CHEAPEST_ARC then GUIDED_LOCAL_SEARCH, stopped by the
  search budget ``budget_s``. (PATH_CHEAPEST_ARC and the weight 1000 gave the shortest largest routes
  in 10 s at T200R20 and T500R50 among the first-solution strategies and weights 100 / 1000 / 10000
  tried here.)

OR-Tools routing has no random seed (its search is deterministic up to the time limit), so ``seed`` is
only recorded. When the search finds no solution the routes are all empty (the evaluator reports every
task unvisited) and ``info["status"]`` says why.
"""

from __future__ import annotations

import importlib.metadata
import math
import time
from dataclasses import asdict, dataclass, replace

import numpy as np
from ortools.constraint_solver import pywrapcp, routing_enums_pb2

from baselines.tasks.limits import Deadline
from mrtpp.problem import Problem, Solution


@dataclass(frozen=True)
class ORToolsSettings:
    """Every option of the OR-Tools adapter (one place; profiles below).

    Attributes
    ----------
    first_solution : a ``FirstSolutionStrategy`` name.
    metaheuristic : a ``LocalSearchMetaheuristic`` name.
    solution_limit : stop after this many solutions (``None``: no limit).
    minmax : add the distance dimension with a global span cost.
    span_cost_coefficient : weight of the longest route against the total distance (min-max only).
    budget_s : search budget in seconds (``None``: only the failure limit bounds the search).
    """

    first_solution: str = "PARALLEL_CHEAPEST_INSERTION"
    metaheuristic: str = "TABU_SEARCH"
    solution_limit: int | None = 100
    minmax: bool = False
    span_cost_coefficient: int = 1000
    budget_s: float | None = None


PAPER = ORToolsSettings()
MINMAX = ORToolsSettings(first_solution="PATH_CHEAPEST_ARC", metaheuristic="GUIDED_LOCAL_SEARCH", solution_limit=None,
                         minmax=True, budget_s=10.0)

_STATUS = {v.number: v.name for v in routing_enums_pb2.RoutingSearchStatus.DESCRIPTOR.enum_types[0].values}


def _node_matrix(problem: Problem) -> np.ndarray:
    """Integer-metre arc costs over tasks ``0..T-1`` then depots ``T..T+R-1`` (depot to depot: 0)."""
    T, R = problem.n_tasks, problem.n_robots
    cost = np.zeros((T + R, T + R), dtype=np.int64)
    cost[:T, :T] = np.rint(problem.C_t)
    cost[T:, :T] = np.rint(problem.C_rt)
    cost[:T, T:] = np.rint(problem.C_tr)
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


class ORToolsSolver:
    """``ortools``: the paper's OR-Tools configuration (total distance, tabu search, 100 solutions)."""

    name = "ortools"
    profile = PAPER

    def __init__(self, **settings) -> None:
        self.settings = replace(self.profile, **settings)
        self.params = asdict(self.settings)

    def solve(self, problem: Problem, *, time_limit: float, seed: int) -> Solution:
        """Build the routing model, search, and read back one route per robot.

        Parameters
        ----------
        problem : the instance; its matrices are rounded to integer metres.
        time_limit : failure limit in seconds; the search stops at its usable share or at ``budget_s``.
        seed : recorded only (OR-Tools routing has no seed).
        """
        s = self.settings
        deadline = Deadline.begin(time_limit, s.budget_s)
        T, R = problem.n_tasks, problem.n_robots
        depots = [T + i for i in range(R)]
        manager = pywrapcp.RoutingIndexManager(T + R, R, depots, depots)
        routing = pywrapcp.RoutingModel(manager)
        cost = _node_matrix(problem)
        arc = routing.RegisterTransitMatrix(cost.tolist())
        routing.SetArcCostEvaluatorOfAllVehicles(arc)
        demand = routing.RegisterUnaryTransitVector([1] * T + [0] * R)
        routing.AddDimensionWithVehicleCapacity(demand, 0, [int(c) for c in problem.max_tasks], True, "tasks")
        if s.minmax:
            limits = [_integer_limit_m(d, int(c), cost) for d, c in zip(problem.max_distance, problem.max_tasks)]
            routing.AddDimensionWithVehicleCapacity(arc, 0, limits, True, "distance")
            routing.GetDimensionOrDie("distance").SetGlobalSpanCostCoefficient(s.span_cost_coefficient)
        search = pywrapcp.DefaultRoutingSearchParameters()
        search.first_solution_strategy = getattr(routing_enums_pb2.FirstSolutionStrategy, s.first_solution)
        search.local_search_metaheuristic = getattr(routing_enums_pb2.LocalSearchMetaheuristic, s.metaheuristic)
        if s.solution_limit is not None:
            search.solution_limit = s.solution_limit
        search_s = deadline.remaining_s()
        search.time_limit.FromMilliseconds(max(1, int(1000 * search_s)))
        begun = time.perf_counter()
        assignment = routing.SolveWithParameters(search)
        searched_s = time.perf_counter() - begun
        routes: list[list[int]] = [[] for _ in range(R)]
        if assignment is not None:
            for robot in range(R):
                index = assignment.Value(routing.NextVar(routing.Start(robot)))
                while not routing.IsEnd(index):
                    routes[robot].append(manager.IndexToNode(index))
                    index = assignment.Value(routing.NextVar(index))
        info = {
            "backend": f"ortools {importlib.metadata.version('ortools')}",
            "status": _STATUS.get(routing.status(), str(routing.status())),
            "search_s": searched_s,
            "search_limit_s": search_s,
            "stopped_by": deadline.reason if searched_s >= 0.95 * search_s else "search end",
            "seed": seed,
            "seed_used": False,
            **self.params,
        }
        return Solution(routes, info)


class ORToolsMinMaxSolver(ORToolsSolver):
    """``ortools-minmax``: distance dimension with a global span cost, guided local search, a budget."""

    name = "ortools-minmax"
    profile = MINMAX
    anytime = True  # stopped by the grid's search budget (``budget_s``)
