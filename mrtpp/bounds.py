"""Lower bounds on the largest route (the objective of equation (2)) that hold on any non-negative matrices.

OVS cost matrices are neither symmetric nor metric: a route through other
tasks can be shorter than a task's direct legs, so ``max_j min_i (C_rt[i, j] + C_tr[j, i])`` is no bound
there. Every bound here is computed over shortest-path closures instead, and each is a bound on the
largest route of every solution that visits every task and keeps the limits of equation (2):

* closure: ``D_t`` is the all-pairs shortest-path closure of ``C_t`` (never formed, see below). In a route, the
  stretch from one task to a later one only passes through tasks, so it is at least their ``D_t`` entry;
  the stretch from robot ``i``'s depot to a task is at least ``out[i, j] = min_k C_rt[i, k] + D_t[k, j]``
  and the stretch back at least ``back[j, i] = min_k D_t[j, k] + C_tr[k, i]``. A robot that visits task
  ``j`` therefore travels at least its closed round trip ``rt[i, j] = out[i, j] + back[j, i]``, the
  shortest depot -> j -> depot walk in its graph, whatever else it visits.
* ``round_trip_m = max_j min_i rt[i, j]``: every task is visited by some robot (any complete solution).
* ``matching_m``: the smallest ``z`` at which every task can be given to a robot with ``rt[i, j] <= z``
  and ``rt[i, j] <= max_distance[i]``, robot ``i`` taking at most ``cap_i(z)`` tasks. An optimal
  solution of value ``z*`` is such an assignment at ``z = z*`` (each route is at least the round trip of
  each of its tasks), so the smallest ``z`` is at most ``z*``. The capacity ``cap_i(z)`` is the largest
  ``k <= max_tasks[i]`` for which ``route_m(i, k) <= min(z, max_distance[i])``, where ``route_m(i, k)``
  is a lower bound on any route of robot ``i`` through ``k`` tasks it may take at ``z``: a route is a
  cycle through the depot and its ``k`` tasks, each node left (and entered) by exactly one arc, so its
  length is at least the depot's cheapest closure arc out plus, over its tasks, each task's cheapest
  closure arc out (to another task or to the depot); the ``k`` cheapest tasks give the bound, and the
  same holds with arcs in. For ``k = 1`` it is the least round trip.
  Feasibility in ``z`` only changes where ``z`` meets an ``rt`` value or a ``route_m`` value, and it
  only turns from false to true, so a bisection over the sorted ``rt`` values, then over the
  ``route_m`` values between the last infeasible and the first feasible one, finds the smallest ``z``
  exactly; each step is one maximum flow from the tasks to the robots with capacities ``cap_i(z)`` (a
  bipartite matching of tasks to robot slots, as in the ``threshold`` search of
  ``baselines/tasks/milp_lkh3.py``). Should no assignment respect ``max_distance`` (the instance has no
  feasible solution), the search runs again without it, so the bound stays finite and holds for every
  complete solution within ``max_tasks``; ``distance_limited`` then says so.

Cost: ``out`` and ``back`` by one dense Dijkstra per depot and direction (``O(R T^2)``, numba), then ``O(log(R T))``
maximum flows on graphs of ``R + T`` nodes and at most ``R T`` arcs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit
from scipy.sparse.csgraph import maximum_flow

from mrtpp.problem import Problem


@dataclass(frozen=True)
class LowerBounds:
    """Every bound of the module docstring, in metres.

    Attributes
    ----------
    round_trip_m : ``max_j min_i`` closed round trip; holds for every complete solution.
    matching_m : the capacitated bottleneck matching over the round trips; holds for every feasible
        solution (or, when ``distance_limited`` is false, every complete one within ``max_tasks``).
    distance_limited : whether ``matching_m`` kept the ``max_distance`` limits (false only when no
        assignment respects them, i.e. the instance has no feasible solution).
    """

    round_trip_m: float
    matching_m: float
    distance_limited: bool

    @property
    def best_m(self) -> float:
        """The strongest of the bounds."""
        return max(self.round_trip_m, self.matching_m)


@njit(cache=True)
def legs_through_tasks(start, C_t):
    """``out[i, j] = min_k start[i, k] + D_t[k, j]``: shortest walks from each source to each task (metres).

    ``start[i, k]`` is source ``i``'s direct leg to task ``k`` and ``C_t`` the task-task costs; the walk may
    pass through any tasks, so ``D_t`` (the closure of ``C_t``) is never formed: one dense Dijkstra per
    source, ``O(T^2)`` each, instead of an ``O(T^3)`` Floyd-Warshall (non-negative costs).
    """
    n_sources, n = start.shape
    out = np.empty((n_sources, n))
    done = np.empty(n, dtype=np.bool_)
    for i in range(n_sources):
        dist = start[i].copy()
        done[:] = False
        for _ in range(n):
            nearest, best = -1, np.inf
            for j in range(n):
                if not done[j] and dist[j] < best:
                    nearest, best = j, dist[j]
            if nearest < 0:
                break  # the rest is unreachable
            done[nearest] = True
            row = C_t[nearest]
            for j in range(n):
                length = best + row[j]
                dist[j] = length if length < dist[j] else dist[j]
        out[i] = dist
    return out


@dataclass(frozen=True)
class Closure:
    """Closure legs of every robot's graph (metres).

    Attributes
    ----------
    out : (R, T) shortest depot ``i`` -> task ``j`` walk through tasks.
    back : (T, R) shortest task ``j`` -> depot ``i`` walk through tasks.
    round_trip : (R, T) ``out[i, j] + back[j, i]``.
    next_task : (T,) cheapest closure arc from each task to another task (``inf`` for one task).
    prev_task : (T,) cheapest closure arc into each task from another task.
    """

    out: np.ndarray
    back: np.ndarray
    round_trip: np.ndarray
    next_task: np.ndarray
    prev_task: np.ndarray


def closure(problem: Problem) -> Closure:
    """The shortest-path closure of every robot's graph (its depot and the tasks).

    ``out`` runs forwards from each depot, ``back`` backwards to each depot (the same search on the
    transposed costs). The cheapest closure arc out of a task is its cheapest direct arc to another task:
    a shortest walk to another task starts with one such arc and costs are non-negative.
    """
    out = legs_through_tasks(problem.C_rt, problem.C_t)
    back = legs_through_tasks(np.ascontiguousarray(problem.C_tr.T), np.ascontiguousarray(problem.C_t.T)).T
    others = problem.C_t.copy()
    np.fill_diagonal(others, np.inf)
    return Closure(out, back, out + back.T, others.min(axis=1), others.min(axis=0))


class _Matching:
    """The feasibility test of ``matching_m`` at a threshold ``z`` (module docstring)."""

    def __init__(self, problem: Problem, legs: Closure, limit_m: np.ndarray) -> None:
        self.legs = legs
        self.limit_m = limit_m
        self.allowed = legs.round_trip <= limit_m[:, None]
        self.max_tasks = np.minimum(problem.max_tasks, problem.n_tasks)
        self.leave = np.minimum(legs.back.T, legs.next_task[None, :])  # (R, T) cheapest arc out of a task
        self.enter = np.minimum(legs.out, legs.prev_task[None, :])  # (R, T) cheapest arc into a task

    def route_m(self, eligible: np.ndarray) -> np.ndarray:
        """(R, K) lower bound on a route of robot ``i`` through ``k + 1`` of its eligible tasks."""
        K = int(self.max_tasks.max())

        def cheapest(node_cost: np.ndarray, depot_cost: np.ndarray) -> np.ndarray:
            costs = np.sort(np.where(eligible, node_cost, np.inf), axis=1)[:, :K]
            depot = depot_cost.min(axis=1, initial=np.inf, where=eligible)
            return depot[:, None] + np.cumsum(costs, axis=1)

        bound = np.maximum(cheapest(self.leave, self.legs.out), cheapest(self.enter, self.legs.back.T))
        bound[:, 0] = np.where(eligible, self.legs.round_trip, np.inf).min(axis=1)
        return bound

    def eligible(self, z: float) -> np.ndarray:
        """(R, T) pairs whose round trip is within ``z`` and the robot's ``max_distance``."""
        return self.allowed & (self.legs.round_trip <= z)

    def feasible(self, z: float, eligible: np.ndarray) -> bool:
        """Can every task go to a robot eligible for it at ``z`` within ``cap_i(z)``?"""
        routes = self.route_m(eligible)
        fits = routes <= np.minimum(z, self.limit_m)[:, None]
        caps = np.minimum(fits.sum(axis=1), self.max_tasks)
        if caps.sum() < eligible.shape[1] or not (eligible & (caps > 0)[:, None]).any(axis=0).all():
            return False
        R, T = eligible.shape
        robot, task = np.nonzero(eligible & (caps > 0)[:, None])
        source, sink = R + T, R + T + 1
        tails = np.r_[np.full(T, source), R + task, np.arange(R)]
        heads = np.r_[R + np.arange(T), robot, np.full(R, sink)]
        capacity = np.r_[np.ones(T + len(task)), caps].astype(np.int32)
        graph = sp.csr_array((capacity, (tails, heads)), shape=(R + T + 2, R + T + 2))
        return maximum_flow(graph, source, sink).flow_value == T


def _first_true(values: np.ndarray, test) -> int:
    """Index of the first value where the monotone ``test`` holds (``len(values)`` if none)."""
    low, high = 0, len(values)
    while low < high:
        middle = (low + high) // 2
        if test(values[middle]):
            high = middle
        else:
            low = middle + 1
    return low


def _smallest_threshold(matching: _Matching) -> float:
    """The smallest ``z`` that passes the matching test (``inf`` if none)."""
    values = np.unique(matching.legs.round_trip[matching.allowed])
    at = _first_true(values, lambda z: matching.feasible(z, matching.eligible(z)))
    below = values[at - 1] if at > 0 else -math.inf
    above = values[at] if at < len(values) else math.inf
    eligible = matching.eligible(below)
    routes = matching.route_m(eligible)
    inside = np.unique(routes[(routes > below) & (routes < above)])
    found = _first_true(inside, lambda z: matching.feasible(z, eligible))
    return float(inside[found]) if found < len(inside) else float(above)


def lower_bounds(problem: Problem) -> LowerBounds:
    """Every bound of the module docstring for ``problem`` (metres)."""
    legs = closure(problem)
    round_trip_m = float(legs.round_trip.min(axis=0).max())
    matching_m = _smallest_threshold(_Matching(problem, legs, problem.max_distance))
    if math.isfinite(matching_m):
        return LowerBounds(round_trip_m, matching_m, True)
    unlimited = _Matching(problem, legs, np.full(problem.n_robots, math.inf))
    return LowerBounds(round_trip_m, _smallest_threshold(unlimited), False)


def lower_bound_m(problem: Problem) -> float:
    """Lower bound on the largest route of any feasible solution, in metres, valid on any non-negative
    matrices (metric or not): the strongest bound of :func:`lower_bounds`."""
    return lower_bounds(problem).best_m
