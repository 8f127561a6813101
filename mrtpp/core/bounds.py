"""Lower bounds on the largest route (the objective of equation (2)) that hold on any non-negative matrices.

OVS cost matrices are neither symmetric nor metric: a route through other
tasks can be shorter than a task's direct legs, so ``max_j min_i (C_rt[i, j] + C_tr[j, i])`` is no bound
there. The round-trip and matching bounds are computed over shortest-path closures instead, the forest
bound over the legs a route is charged, and each is a bound on the largest route of every solution that
visits every task and keeps the limits of equation (2):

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
  ``mrtpp/baselines/tasks/milp_lkh3.py``). Should no assignment respect ``max_distance`` (the instance has no
  feasible solution), the search runs again without it, so the bound stays finite and holds for every
  complete solution within ``max_tasks``; ``distance_limited`` then says so.

* ``forest_m``: a bound on the sum of the route lengths, turned into one on the largest route (a Lagrangian
  relaxation in the manner of Held and Karp's 1-tree bound for the travelling salesman, over forests
  rooted at the depots). It counts every leg of every route, so it can use the direct matrix entries,
  which are what a route is charged (and at least their closure). Take any complete solution and let
  ``U`` be the robots with a non-empty route.

  - Orientation: a leg between tasks ``a`` and ``b`` costs at least ``w(a, b) = min(C_t[a, b], C_t[b, a])``
    and one between robot ``i``'s depot and task ``j``, out or back, at least
    ``w_i(j) = min(C_rt[i, j], C_tr[j, i])``; so each route costs at least the sum of ``w`` over the
    undirected edges it uses (a single-task route uses its depot edge twice).
  - Penalties: for any reals ``pi_j`` (tasks) and ``lam_i`` (depots), add ``pi_a + pi_b`` to each task
    edge and ``lam_i + pi_j`` to each depot edge. Each task is an end of exactly two of the routes' edges
    and each depot of ``U`` of exactly two, so the penalised sum is the plain one plus
    ``2 sum_j pi_j + 2 sum_{i in U} lam_i``. Penalised costs may be negative; nothing below needs them
    to be non-negative.
  - Forest: drop each route's last edge (back to its depot). What is left is a path from each depot of
    ``U`` through its tasks: a forest in which every task is joined to exactly one depot, a depot of ``U``
    has one edge and any other depot none. Merging the depots into one root makes it a spanning tree of
    the root and the tasks. Robot ``i``'s dropped edge costs at least ``m_i = min_j (w_i(j) + lam_i +
    pi_j)`` penalised, so the dropped edges cost at least ``m_i`` summed over the forest's depot edges.
    Adding ``m_i`` to each depot edge, the penalised sum is therefore at least the cost ``Phi`` of a
    minimum spanning tree of the merged graph whose root edge to ``j`` costs ``min_i (w_i(j) + lam_i +
    pi_j + m_i)`` (one dense Prim, ``O(R T + T^2)``), and the routes' total is at least
    ``A - 2 sum_{i in U} lam_i`` with ``A = Phi - 2 sum_j pi_j``.
  - Largest route: in a solution within ``max_distance`` whose largest route is ``z``, robot ``i`` of
    ``U`` travels at most ``min(z, D_i)`` (``D_i`` its ``max_distance``), so
    ``sum_{i in U} (min(z, D_i) + 2 lam_i) >= A``, and ``h(z) = sum_i max(0, min(z, D_i) + 2 lam_i)``,
    which is at least that sum, is at least ``A``. ``h`` is continuous, non-decreasing and piecewise
    linear with its kinks at the ``D_i`` and the ``-2 lam_i``, so the smallest ``z >= 0`` with
    ``h(z) >= A`` is found exactly (a bisection over the sorted kinks, then one linear step) and is at
    most the largest route of every such solution. Should no ``z`` reach ``A``, there is no such
    solution and, as for ``matching_m``, the bound is computed again without ``max_distance``.

  The bound holds for every choice of ``pi`` and ``lam``; a subgradient ascent picks them (steps along
  each task's surplus of edges over two and each depot's over one per used robot, shrinking
  geometrically) and the best ``z`` seen is kept. Robots with the same ``w_i`` and ``max_distance``
  share one ``lam`` (a special case of the above, which spares the ascent the ties among copies of one
  depot) and step along their mean surplus. With one depot and no limits the bound is the sum's bound
  over ``R``: it grows with the tours where ``round_trip_m`` stays at the farthest task. It keeps only
  the cheaper direction of each pair, so it is weaker on strongly asymmetric matrices.

Cost: ``out`` and ``back`` by one dense Dijkstra per depot and direction (``O(R T^2)``, numba), then ``O(log(R T))``
maximum flows on graphs of ``R + T`` nodes and at most ``R T`` arcs; ``forest_m`` one Prim per ascent step
(:data:`FOREST_STEPS` steps) on a symmetrised copy of ``C_t`` (``8 T^2`` bytes). Measured on the 2-core
development machine with other jobs running: T200R50 (OVS) 0.01 s for the closure bounds and 0.05 s for
``forest_m``; T500R50 (OVS) 0.04 s and 0.16 s; T5000R500 (random points) 65 s and 32 s.
"""

from __future__ import annotations

import math
import weakref
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit
from scipy.sparse.csgraph import maximum_flow

from mrtpp.core.problem import Problem


@dataclass(frozen=True)
class LowerBounds:
    """Every bound of the module docstring, in metres.

    Attributes
    ----------
    round_trip_m : ``max_j min_i`` closed round trip; holds for every complete solution.
    matching_m : the capacitated bottleneck matching over the round trips; holds for every feasible
        solution (or, when ``distance_limited`` is false, every complete one within ``max_tasks``).
    forest_m : the depot-forest bound on the sum of the routes, as a bound on the largest; holds like
        ``matching_m``.
    distance_limited : whether ``matching_m`` and ``forest_m`` kept the ``max_distance`` limits (false
        only when one of them shows that no solution respects them).
    """

    round_trip_m: float
    matching_m: float
    forest_m: float
    distance_limited: bool

    @property
    def best_m(self) -> float:
        """The strongest of the bounds."""
        return max(self.round_trip_m, self.matching_m, self.forest_m)


@njit(cache=True, nogil=True)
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


def _legs(start: np.ndarray, C_t: np.ndarray, threads: int) -> np.ndarray:
    """:func:`legs_through_tasks` of every source, ranges of sources on ``threads`` threads (the kernel
    releases the GIL; each row is computed alone, so the result is the same for every thread count)."""
    if threads <= 1 or len(start) < 2:
        return legs_through_tasks(start, C_t)
    cuts = np.linspace(0, len(start), min(threads, len(start)) + 1).astype(int)
    with ThreadPoolExecutor(threads) as pool:
        blocks = pool.map(lambda k: legs_through_tasks(start[cuts[k]:cuts[k + 1]], C_t), range(len(cuts) - 1))
        return np.vstack(list(blocks))


def closure(problem: Problem, threads: int = 1) -> Closure:
    """The shortest-path closure of every robot's graph (its depot and the tasks), on ``threads`` threads.

    ``out`` runs forwards from each depot, ``back`` backwards to each depot (the same search on the
    transposed costs). The cheapest closure arc out of a task is its cheapest direct arc to another task:
    a shortest walk to another task starts with one such arc and costs are non-negative.
    """
    out = _legs(problem.C_rt, problem.C_t, threads)
    back = _legs(np.ascontiguousarray(problem.C_tr.T), np.ascontiguousarray(problem.C_t.T), threads).T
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


FOREST_STEPS = 300
"""Subgradient steps of :func:`forest_bound_m`, one Prim each. 3000 steps raise the bound by 0.4% at most on
the twelve min-max mTSP instances of the literature (51 to 150 cities), by 0.05% on 1000 random cities
with 10 robots at one depot and by 3.4% with 100."""

FOREST_FIRST_STEP = 0.1
"""The ascent's first step, as a share of the mean edge of the forest without penalties; steps then shrink
geometrically to 1% of it at the last."""


@njit(cache=True)
def _penalised_forest(task_w, depot_w, pi, lam, degree, depot_degree):
    """``Phi`` of the module docstring: the minimum spanning tree of the tasks and the merged depots.

    ``task_w`` is the symmetric ``w``, ``depot_w[c, j]`` the ``w_c(j)`` of depot class ``c``. On return
    ``depot_degree[c]`` counts the tree's edges to class ``c`` and ``degree[j]`` task ``j``'s tree edges
    plus the dropped edges charged to it (to the task attaining ``m_c``, once per edge of class ``c``).
    Dense Prim: ``O(R T + T^2)``.
    """
    n_classes, n = depot_w.shape
    cheapest = np.empty(n_classes)
    cheapest_task = np.empty(n_classes, dtype=np.int64)
    for c in range(n_classes):
        best, task = np.inf, 0
        for j in range(n):
            if depot_w[c, j] + pi[j] < best:
                best, task = depot_w[c, j] + pi[j], j
        cheapest[c], cheapest_task[c] = best + lam[c], task
    key = np.full(n, np.inf)
    parent = np.empty(n, dtype=np.int64)  # -1 - c for a root edge of class c
    for c in range(n_classes):
        for j in range(n):
            length = depot_w[c, j] + lam[c] + cheapest[c]
            if length < key[j]:
                key[j], parent[j] = length, -1 - c
    key += pi
    degree[:] = 0
    depot_degree[:] = 0
    in_tree = np.zeros(n, dtype=np.bool_)
    total = 0.0
    nearest = int(np.argmin(key))
    for _ in range(n):
        total += key[nearest]
        in_tree[nearest] = True
        degree[nearest] += 1
        if parent[nearest] < 0:
            depot_degree[-1 - parent[nearest]] += 1
        else:
            degree[parent[nearest]] += 1
        row, here = task_w[nearest], pi[nearest]
        following, best = -1, np.inf
        for v in range(n):
            if not in_tree[v]:
                length = row[v] + here + pi[v]
                if length < key[v]:
                    key[v], parent[v] = length, nearest
                if key[v] < best:
                    following, best = v, key[v]
        nearest = following
    for c in range(n_classes):
        degree[cheapest_task[c]] += depot_degree[c]
    return total


@njit(cache=True)
def _route_room_m(z, lam, limit_m, count):
    """``h(z)`` of the module docstring, over depot classes of ``count`` robots each."""
    room = 0.0
    for c in range(len(lam)):
        share = min(z, limit_m[c]) + 2.0 * lam[c]
        if share > 0.0:
            room += count[c] * share
    return room


@njit(cache=True)
def _smallest_largest_route_m(total_m, lam, limit_m, count):
    """The smallest ``z >= 0`` with ``h(z) >= total_m`` (``inf`` if none): first the kinks, then a linear step."""
    if total_m <= 0.0:
        return 0.0
    kinks = np.sort(np.concatenate((limit_m, -2.0 * lam)))
    low, high = 0, len(kinks)
    while low < high:
        middle = (low + high) // 2
        if _route_room_m(kinks[middle], lam, limit_m, count) >= total_m:
            high = middle
        else:
            low = middle + 1
    above = kinks[low] if low < len(kinks) else np.inf
    below = kinks[low - 1]  # h is 0 at the first kink, so low >= 1
    slope = 0
    for c in range(len(lam)):
        if -2.0 * lam[c] <= below < limit_m[c]:
            slope += count[c]
    if slope == 0:
        return max(above, 0.0)
    step = (total_m - _route_room_m(below, lam, limit_m, count)) / slope
    return max(min(above, below + step), 0.0)


def forest_bound_m(problem: Problem, limit_m: np.ndarray, steps: int = FOREST_STEPS) -> float:
    """``forest_m`` of the module docstring: the depot-forest bound on the largest route (metres).

    Parameters
    ----------
    problem : the instance.
    limit_m : (R,) each robot's ``max_distance`` (``inf`` for none).
    steps : subgradient steps; any number gives a valid bound, more give a stronger one.

    Returns
    -------
    The largest ``z`` found; ``inf`` when the penalised forest shows that no complete solution keeps
    ``limit_m``.
    """
    robot_w = np.minimum(problem.C_rt, problem.C_tr.T)
    _, first, count = np.unique(np.c_[robot_w, limit_m], axis=0, return_index=True, return_counts=True)
    depot_w = np.ascontiguousarray(robot_w[first])  # one row per class of robots with equal w_i and D_i
    class_limit_m = np.ascontiguousarray(limit_m[first], dtype=np.float64)
    task_w = np.minimum(problem.C_t, problem.C_t.T)
    T, n_classes = problem.n_tasks, len(first)
    degree = np.empty(T, dtype=np.int64)
    depot_degree = np.empty(n_classes, dtype=np.int64)
    plain_m = _penalised_forest(task_w, depot_w, np.zeros(T), np.zeros(n_classes), degree, depot_degree)
    step = FOREST_FIRST_STEP * plain_m / T
    shrink = 0.01 ** (1.0 / max(steps - 1, 1))
    pi = np.zeros(T)
    lam = -depot_w.min(axis=1)  # each depot's nearest task joins it at no cost in the first forest
    best_m = 0.0
    for _ in range(steps):
        total_m = _penalised_forest(task_w, depot_w, pi, lam, degree, depot_degree) - 2.0 * pi.sum()
        z = _smallest_largest_route_m(total_m, lam, class_limit_m, count)
        best_m = max(best_m, z)
        if not math.isfinite(z):
            break
        used = np.minimum(z, class_limit_m) + 2.0 * lam > 0.0
        surplus_tasks = degree - 2.0
        surplus_depots = 2.0 * (depot_degree / count - used)
        if not (surplus_tasks.any() or surplus_depots.any()):
            break  # a zero subgradient: every task has two edges and every used depot one, the ascent stops
        pi += step * surplus_tasks
        lam += step * surplus_depots
        step *= shrink
    return float(best_m)


_KNOWN: "weakref.WeakKeyDictionary[Problem, LowerBounds]" = weakref.WeakKeyDictionary()
"""The bounds already computed, per problem object (a problem is immutable and compared by identity)."""


def lower_bounds(problem: Problem, threads: int = 1) -> LowerBounds:
    """Every bound of the module docstring for ``problem`` (metres), computed once per problem object
    (the closure on ``threads`` threads: the benchmark harness gives it the matrix builder's cores).

    The benchmark harness computes them when it builds a problem, before any solver's clock starts (like
    the matrices); a solver forked from it that asks again, for example through :func:`search_bound_m`,
    gets them without cost. A problem built or unpickled elsewhere (a Dask worker) computes them anew.
    """
    known = _KNOWN.get(problem)
    if known is None:
        known = _KNOWN[problem] = _lower_bounds(problem, threads)
    return known


def _lower_bounds(problem: Problem, threads: int) -> LowerBounds:
    legs = closure(problem, threads)
    round_trip_m = float(legs.round_trip.min(axis=0).max())
    matching_m = _smallest_threshold(_Matching(problem, legs, problem.max_distance))
    forest_m = forest_bound_m(problem, problem.max_distance) if math.isfinite(matching_m) else math.inf
    if math.isfinite(forest_m):
        return LowerBounds(round_trip_m, matching_m, forest_m, True)
    unlimited = np.full(problem.n_robots, math.inf)
    return LowerBounds(round_trip_m, _smallest_threshold(_Matching(problem, legs, unlimited)),
                       forest_bound_m(problem, unlimited), False)


def lower_bound_m(problem: Problem, threads: int = 1) -> float:
    """Lower bound on the largest route of any feasible solution, in metres, valid on any non-negative
    matrices (metric or not, asymmetric or not): the strongest bound of :func:`lower_bounds`."""
    return lower_bounds(problem, threads).best_m


def search_bound_m(problem: Problem) -> float:
    """The larger of the round-trip and matching bounds (metres): the target the anytime baselines aim their
    searches at inside a solve. It leaves out the forest bound of :func:`lower_bound_m`, whose ascent
    (0.16 s at T500R50) would not fit a short search budget; on the paper's instances the two agree.
    When the problem's :func:`lower_bounds` are known (the harness computed them), it is read from them."""
    known = _KNOWN.get(problem)
    if known is not None and known.distance_limited:
        return max(known.round_trip_m, known.matching_m)
    legs = closure(problem)
    round_trip_m = float(legs.round_trip.min(axis=0).max())
    matching_m = _smallest_threshold(_Matching(problem, legs, problem.max_distance))
    if not math.isfinite(matching_m):
        matching_m = _smallest_threshold(_Matching(problem, legs, np.full(problem.n_robots, math.inf)))
    return max(round_trip_m, matching_m)
