"""A min-max insertion construction: the first solution of the ``ortools-minmax`` search (Section V).

Every route starts empty at its robot's depot. Each step looks at every task not yet placed and its
best insertion: the robot and position that leave the receiving route shortest (closed length, back to
the robot's own depot), among routes with room (``max_tasks``) that stay within ``max_distance``. The
task whose best insertion is the longest is placed first (the hardest task goes while routes still have
room), at that best insertion. Choosing by the length of the receiving route, not by the added
distance, is what balances the routes: a short route takes a task a long one would take more cheaply.
A task that fits nowhere within ``max_distance`` goes where it lengthens a route with room the least
(the search then repairs it or the evaluator reports it).

Complexity: each task keeps its best insertion per robot; a placement changes one route, so only that
robot's column is recomputed, ``O(T L)`` for routes of at most ``L`` tasks, plus ``O(T R)`` to pick
the next task: ``O(T^2 (R + L))`` in all (10 ms at T200R20, 100 ms at T500R50 here). Numba, like the
other kernels.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from mrtpp.core.problem import Problem


@njit(cache=True)
def _best_insertion(i, j, route, n, length, C_rt, C_t, C_tr):
    """Closed length of route ``i`` (``route[:n]``, ``length`` m) with task ``j`` at its best position."""
    if n == 0:
        return C_rt[i, j] + C_tr[j, i], 0
    best = C_rt[i, j] + C_t[j, route[0]] - C_rt[i, route[0]]
    where = 0
    for p in range(1, n):
        a, b = route[p - 1], route[p]
        added = C_t[a, j] + C_t[j, b] - C_t[a, b]
        if added < best:
            best, where = added, p
    last = route[n - 1]
    added = C_t[last, j] + C_tr[j, i] - C_tr[last, i]
    if added < best:
        best, where = added, n
    return length + best, where


@njit(cache=True)
def _column(i, routes, n_route, lengths, placed, C_rt, C_t, C_tr, max_tasks, max_distance, fit, spill, at):
    """Recompute robot ``i``'s best insertion of every unplaced task (within the limit, and any)."""
    T = C_t.shape[0]
    for j in range(T):
        if placed[j]:
            continue
        if n_route[i] >= max_tasks[i]:
            fit[j, i] = np.inf
            spill[j, i] = np.inf
            continue
        new_length, where = _best_insertion(i, j, routes[i], n_route[i], lengths[i], C_rt, C_t, C_tr)
        at[j, i] = where
        spill[j, i] = new_length - lengths[i]
        fit[j, i] = new_length if new_length <= max_distance[i] else np.inf


@njit(cache=True)
def balanced_routes(C_rt, C_t, C_tr, max_tasks, max_distance):
    """The construction of the module docstring: ``(routes (R, max L) padded with -1, lengths (R,))``."""
    R, T = C_rt.shape
    width = max(1, min(T, int(max_tasks.max())))
    routes = np.full((R, width), -1, dtype=np.int64)
    n_route = np.zeros(R, dtype=np.int64)
    lengths = np.zeros(R)
    placed = np.zeros(T, dtype=np.bool_)
    fit = np.full((T, R), np.inf)
    spill = np.full((T, R), np.inf)
    at = np.zeros((T, R), dtype=np.int64)
    for i in range(R):
        _column(i, routes, n_route, lengths, placed, C_rt, C_t, C_tr, max_tasks, max_distance, fit, spill, at)
    for _ in range(T):
        task, robot, worst, spilled = -1, -1, -np.inf, True
        for j in range(T):
            if placed[j]:
                continue
            i_best = np.argmin(fit[j])
            if np.isfinite(fit[j, i_best]):
                if spilled or fit[j, i_best] > worst:
                    task, robot, worst, spilled = j, i_best, fit[j, i_best], False
            elif spilled and task < 0:
                task, robot = j, np.argmin(spill[j])
        where = at[task, robot]
        n = n_route[robot]
        for p in range(n, where, -1):
            routes[robot, p] = routes[robot, p - 1]
        routes[robot, where] = task
        n_route[robot] = n + 1
        lengths[robot] += spill[task, robot]
        placed[task] = True
        _column(robot, routes, n_route, lengths, placed, C_rt, C_t, C_tr, max_tasks, max_distance, fit, spill, at)
    return routes, lengths


def balanced_insertion(problem: Problem) -> list[list[int]]:
    """Routes of the min-max insertion construction (task ids in visiting order, one list per robot)."""
    T = problem.n_tasks
    capacity = np.minimum(np.asarray(problem.max_tasks, dtype=np.int64), T)
    routes, _ = balanced_routes(problem.C_rt, problem.C_t, problem.C_tr, capacity,
                                np.asarray(problem.max_distance, dtype=np.float64))
    return [[int(task) for task in row if task >= 0] for row in routes]
