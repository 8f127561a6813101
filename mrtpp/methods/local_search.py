"""``auction-ls``: the proposed auction (Section IV-B) followed by a min-max local search.

The auction's routes are a start; an iterated local search then shortens them on the objective of
equation (2), the largest route, read as the sorted vector of route lengths compared lexicographically
from the longest down: a move counts when it shortens the longest of the routes it changes, or keeps
that one and shortens the other. Every move keeps every constraint (``max_tasks``, ``max_distance``,
each robot back to its own depot) and never makes a route that already breaks one worse. Matrices may be
asymmetric and non-metric: every move is priced on directed arcs and checked on the route lengths
recomputed leg by leg in the evaluator's order.

- between routes (granular: a task and its ``neighbours`` nearest tasks and ``NEAR_DEPOTS`` nearest
  depots): relocate a segment of 1 to 3 tasks (kept in order) next to a neighbour, swap two tasks,
  exchange route tails (2-opt*, no reversal);
- inside a route: or-opt (a segment of 1 to 3 tasks elsewhere, kept in order) and 2-opt (the reversal is
  priced on the reversed arcs);
- perturbation: ruin a few tasks around a random task of the longest route and recreate them one by one
  where the largest route grows least (then the shortest detour, randomly priced up to ``NOISE`` higher),
  then a local search of the routes within ``FOCUS`` of the largest; the perturbed solution is kept when
  its sorted lengths are not worse than the current ones, and the best is returned.

The first local search also leaves routes shorter than ``START_FOCUS`` of the largest alone: improving
the short routes of a large fleet costs most of the time and does not shorten the largest route (moves
between a long route and a short one are still made).

Stopping: by default after ``DEFAULT_ITERATIONS`` perturbations, so a seed gives the same routes on any
machine; a search budget (the stopping rule's) alone searches until that budget is spent (anytime, not
repeatable), and with both the first reached stops. The usable share of the failure limit
(:class:`mrtpp.core.stopping.StoppingRule`, as for every solver) always caps the search.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numba import njit, objmode

from mrtpp.methods.auction import AuctionSolver
from mrtpp.core.errors import InputError
from mrtpp.core.problem import Problem, Solution, evaluate
from mrtpp.core.outcome import Outcome, StopReason
from mrtpp.core.solver import TaskSolverBase, warm_up_problem
from mrtpp.core.stopping import StoppingRule

DEFAULT_ITERATIONS = 100
"""Perturbation rounds of a default solve: a T500R50 solve stays within tens of milliseconds."""

NEIGHBOURS = 16  # nearest tasks of each task that the moves between routes try
NEAR_DEPOTS = 4  # nearest depots of each task, for moves to the ends of (possibly empty) routes
MAX_SEGMENT = 3  # longest segment an or-opt or relocation moves
RUIN_MIN, RUIN_MAX = 3, 8  # tasks removed by one perturbation
START_FOCUS = 0.97  # the first local search leaves routes shorter than this share of the largest alone
FOCUS = 0.97  # and so does the local search after each perturbation
NOISE = 0.3  # a perturbation's detours are priced up to this share higher, at random (diversification)
EPS_M = 1e-7  # screening tolerance on lengths priced by arc differences (metres)
UNLIMITED = 2**62
CLOCK_EVERY = 4  # rounds between two looks at the clock (one look costs about 10 us)

KIND_RELOCATE, KIND_SWAP, KIND_TAILS = 0, 1, 2


@njit(cache=True)
def _smallest(costs, out, key):
    """The ``len(out)`` indices of the smallest ``costs`` into ``out``, smallest first (ties: lower index)."""
    k = len(out)
    size = 0
    for v in range(len(costs)):
        cost = costs[v]
        if size == k and cost >= key[k - 1]:
            continue
        if size < k:
            size += 1
        pos = size - 1
        while pos > 0 and key[pos - 1] > cost:
            key[pos] = key[pos - 1]
            out[pos] = out[pos - 1]
            pos -= 1
        key[pos] = cost
        out[pos] = v


@njit(cache=True)
def neighbour_lists(task_round_trip, depot_round_trip, k_tasks, k_depots):
    """Each task's ``k_tasks`` nearest other tasks and ``k_depots`` nearest depots (robot ids).

    ``task_round_trip[u, v] = C_t[u, v] + C_t[v, u]`` (its diagonal is never a neighbour) and
    ``depot_round_trip[u, i] = C_rt[i, u] + C_tr[u, i]``, in metres.
    """
    n_tasks = task_round_trip.shape[0]
    near_task = np.zeros((n_tasks, k_tasks), dtype=np.int64)
    near_depot = np.zeros((n_tasks, k_depots), dtype=np.int64)
    key = np.empty(max(k_tasks, k_depots) + 1)
    found = np.empty(k_tasks + 1, dtype=np.int64)
    for u in range(n_tasks):
        _smallest(task_round_trip[u], found, key)
        size = 0
        for v in found:
            if v != u and size < k_tasks:
                near_task[u, size] = v
                size += 1
        _smallest(depot_round_trip[u], near_depot[u], key)
    return near_task, near_depot


def joined_matrix(problem: Problem) -> np.ndarray:
    """All legs in one ``(T + R)``-square matrix (metres): task ``j`` is node ``j``, robot ``i``'s depot ``T + i``.

    The search stores each route between two copies of its depot node, so every leg of every move is one
    lookup without a branch (numba does not inline small helpers that take arrays, and each such call
    costs tens of nanoseconds). Depot to depot is 0: an empty route.
    """
    n_tasks = problem.n_tasks
    D = np.zeros((n_tasks + problem.n_robots, n_tasks + problem.n_robots))
    D[:n_tasks, :n_tasks] = problem.C_t
    D[:n_tasks, n_tasks:] = problem.C_tr
    D[n_tasks:, :n_tasks] = problem.C_rt
    return D


@njit(cache=True)
def exact_route_length(depot, route, n, D):
    """Depot node -> ``route[:n]`` -> depot, summed in the order of :func:`mrtpp.core.problem.evaluate` (metres)."""
    if n == 0:
        return 0.0
    length = D[depot, route[0]]
    for k in range(n - 1):
        length += D[route[k], route[k + 1]]
    return length + D[route[n - 1], depot]


@njit(cache=True)
def _refresh_route(r, seq, n_route, length, fwd, route_of, pos_of, D, n_tasks):
    """After ``seq[r, 1:n+1]`` changed: depot sentinels, prefix lengths ``fwd``, task positions, exact length.

    ``fwd[r, k]`` is the length from the depot to ``seq[r, k]``, summed leg by leg as the evaluator does,
    so ``fwd[r, n + 1]`` is the route's exact length.
    """
    n = n_route[r]
    seq[r, 0] = seq[r, n + 1] = n_tasks + r
    fwd[r, 0] = 0.0
    for k in range(1, n + 2):
        fwd[r, k] = fwd[r, k - 1] + D[seq[r, k - 1], seq[r, k]]
    for k in range(1, n + 1):
        route_of[seq[r, k]] = r
        pos_of[seq[r, k]] = k
    length[r] = fwd[r, n + 1] if n > 0 else 0.0


@njit(cache=True)
def _pair_better(new_a, new_b, old_a, old_b, eps):
    """The sorted lengths get lexicographically shorter when two routes change from old to new.

    The routes a move leaves alone cancel out, so the larger of the pair decides, then the smaller.
    """
    new_hi, new_lo = max(new_a, new_b), min(new_a, new_b)
    old_hi, old_lo = max(old_a, old_b), min(old_a, old_b)
    return new_hi < old_hi - eps or (new_hi <= old_hi + eps and new_lo < old_lo - eps)


@njit(cache=True)
def _allowed(count, new_m, old_count, old_m, max_tasks, max_distance_m, eps):
    """Within ``max_tasks`` and ``max_distance``, or no worse than the route was."""
    return (count <= max_tasks or count <= old_count) and \
        (new_m <= max_distance_m + eps or new_m <= old_m + eps)


@njit(cache=True)
def _gain(new_a, new_b, old_a, old_b):
    """A move's effect on the larger of its two routes, then on the smaller (metres, negative = shorter)."""
    return max(new_a, new_b) - max(old_a, old_b), min(new_a, new_b) - min(old_a, old_b)


@njit(cache=True)
def _best_inter(r, seq, n_route, length, fwd, route_of, pos_of, near_task, near_depot, D, max_tasks,
                max_distance, n_tasks):
    """The best granular move between route ``r`` and another: ``(kind, a, b, p, k, q)``, kind -1 if none.

    For each task ``u`` of ``r`` and each neighbour task ``v`` (in route ``s``): relocate a segment of
    ``r`` starting at ``u`` after ``v`` or ending at ``u`` before ``v``, and segments of ``s`` around ``v``
    next to ``u`` the same way; swap ``u`` with ``v`` or with ``v``'s neighbours along ``s``; exchange
    tails so that ``u -> v`` or ``v -> u`` becomes a leg. For each near depot ``s``: segments around
    ``u`` to the front or the back of ``s``, and the tails that start ``s`` at ``u`` or end ``r`` at it.
    Moves are screened on lengths priced by arc differences; :func:`_commit_pair` checks exactly.
    """
    best_hi, best_lo = math.inf, math.inf
    best = (-1, 0, 0, 0, 0, 0)
    n_r = n_route[r]
    dr = n_tasks + r
    k_tasks = near_task.shape[1]
    for i in range(1, n_r + 1):
        u = seq[r, i]
        for t in range(k_tasks + near_depot.shape[1]):
            on_depot = t >= k_tasks
            if on_depot:
                s = near_depot[u, t - k_tasks]
                j = 0
            else:
                s = route_of[near_task[u, t]]
                j = pos_of[near_task[u, t]]
            if s == r:
                continue
            n_s = n_route[s]
            ds = n_tasks + s
            for variant in range(2 if on_depot else 4):
                # even: a segment starting at the task goes after the other; odd: ending at it, before
                if variant < 2:
                    src, dst, at_src, at_dst = r, s, i, j
                else:
                    src, dst, at_src, at_dst = s, r, j, i
                n_src, n_dst = n_route[src], n_route[dst]
                if variant % 2 == 0:
                    g = at_dst + 1
                else:
                    g = n_dst + 1 if on_depot else at_dst
                x, y = seq[dst, g - 1], seq[dst, g]
                for k in range(1, MAX_SEGMENT + 1):
                    f = at_src if variant % 2 == 0 else at_src - k + 1
                    if f < 1 or f + k - 1 > n_src or n_dst + k > max_tasks[dst]:
                        break
                    first, last = seq[src, f], seq[src, f + k - 1]
                    before, after = seq[src, f - 1], seq[src, f + k]
                    inner = fwd[src, f + k - 1] - fwd[src, f]
                    new_src = length[src] - D[before, first] - inner - D[last, after] + D[before, after]
                    new_dst = length[dst] - D[x, y] + D[x, first] + inner + D[last, y]
                    if _allowed(n_src - k, new_src, n_src, length[src], max_tasks[src], max_distance[src], EPS_M) \
                            and _allowed(n_dst + k, new_dst, n_dst, length[dst], max_tasks[dst], max_distance[dst],
                                         EPS_M) \
                            and _pair_better(new_src, new_dst, length[src], length[dst], EPS_M):
                        hi, lo = _gain(new_src, new_dst, length[src], length[dst])
                        if hi < best_hi or (hi == best_hi and lo < best_lo):
                            best_hi, best_lo = hi, lo
                            best = (KIND_RELOCATE, src, dst, f, k, g)
            if not on_depot:
                pu, nu = seq[r, i - 1], seq[r, i + 1]
                for jj in range(max(1, j - 1), min(n_s, j + 1) + 1):
                    w = seq[s, jj]
                    pw, nw = seq[s, jj - 1], seq[s, jj + 1]
                    new_r = length[r] - D[pu, u] - D[u, nu] + D[pu, w] + D[w, nu]
                    new_s = length[s] - D[pw, w] - D[w, nw] + D[pw, u] + D[u, nw]
                    if _allowed(n_r, new_r, n_r, length[r], max_tasks[r], max_distance[r], EPS_M) \
                            and _allowed(n_s, new_s, n_s, length[s], max_tasks[s], max_distance[s], EPS_M) \
                            and _pair_better(new_r, new_s, length[r], length[s], EPS_M):
                        hi, lo = _gain(new_r, new_s, length[r], length[s])
                        if hi < best_hi or (hi == best_hi and lo < best_lo):
                            best_hi, best_lo = hi, lo
                            best = (KIND_SWAP, r, s, i, 1, jj)
            for cut in range(2):
                # r keeps its first cr tasks and takes s's tail after cs; s keeps cs and takes r's tail
                if on_depot:
                    cr, cs = (i - 1, 0) if cut == 0 else (i, n_s)
                else:
                    cr, cs = (i, j - 1) if cut == 0 else (i - 1, j)
                if cs < n_s:
                    new_r = (fwd[r, cr] + D[seq[r, cr], seq[s, cs + 1]] + fwd[s, n_s] - fwd[s, cs + 1]
                             + D[seq[s, n_s], dr])
                else:
                    new_r = fwd[r, cr] + D[seq[r, cr], dr]
                if cr < n_r:
                    new_s = (fwd[s, cs] + D[seq[s, cs], seq[r, cr + 1]] + fwd[r, n_r] - fwd[r, cr + 1]
                             + D[seq[r, n_r], ds])
                else:
                    new_s = fwd[s, cs] + D[seq[s, cs], ds]
                count_r, count_s = cr + n_s - cs, cs + n_r - cr
                if _allowed(count_r, new_r, n_r, length[r], max_tasks[r], max_distance[r], EPS_M) \
                        and _allowed(count_s, new_s, n_s, length[s], max_tasks[s], max_distance[s], EPS_M) \
                        and _pair_better(new_r, new_s, length[r], length[s], EPS_M):
                    hi, lo = _gain(new_r, new_s, length[r], length[s])
                    if hi < best_hi or (hi == best_hi and lo < best_lo):
                        best_hi, best_lo = hi, lo
                        best = (KIND_TAILS, r, s, cr, 0, cs)
    return best


@njit(cache=True)
def _build(kind, a, b, p, k, q, seq, n_route, buf_a, buf_b):
    """The task lists of robots ``a`` and ``b`` after a move, in ``buf_a`` / ``buf_b``; their sizes.

    Relocate: ``seq[a, p:p+k]`` goes before ``seq[b, q]``. Swap: ``seq[a, p]`` with ``seq[b, q]``. Tails:
    ``a`` keeps its first ``p`` tasks and takes ``b``'s after its first ``q``, and the other way round.
    """
    n_a, n_b = n_route[a], n_route[b]
    size_a = size_b = 0
    if kind == KIND_RELOCATE:
        for m in range(1, n_a + 1):
            if m < p or m >= p + k:
                buf_a[size_a] = seq[a, m]
                size_a += 1
        for m in range(1, n_b + 2):
            if m == q:
                for t in range(k):
                    buf_b[size_b] = seq[a, p + t]
                    size_b += 1
            if m <= n_b:
                buf_b[size_b] = seq[b, m]
                size_b += 1
    elif kind == KIND_SWAP:
        for m in range(1, n_a + 1):
            buf_a[size_a] = seq[b, q] if m == p else seq[a, m]
            size_a += 1
        for m in range(1, n_b + 1):
            buf_b[size_b] = seq[a, p] if m == q else seq[b, m]
            size_b += 1
    else:
        for m in range(1, p + 1):
            buf_a[size_a] = seq[a, m]
            size_a += 1
        for m in range(q + 1, n_b + 1):
            buf_a[size_a] = seq[b, m]
            size_a += 1
        for m in range(1, q + 1):
            buf_b[size_b] = seq[b, m]
            size_b += 1
        for m in range(p + 1, n_a + 1):
            buf_b[size_b] = seq[a, m]
            size_b += 1
    return size_a, size_b


@njit(cache=True)
def _commit_pair(kind, a, b, p, k, q, seq, n_route, length, fwd, route_of, pos_of, buf_a, buf_b, D, max_tasks,
                 max_distance, n_tasks):
    """Apply a move between routes ``a`` and ``b`` if, on the exact lengths, it is allowed and better."""
    size_a, size_b = _build(kind, a, b, p, k, q, seq, n_route, buf_a, buf_b)
    capacity = seq.shape[1] - 2
    if size_a > capacity or size_b > capacity:
        return False
    new_a = exact_route_length(n_tasks + a, buf_a, size_a, D)
    new_b = exact_route_length(n_tasks + b, buf_b, size_b, D)
    if not (_allowed(size_a, new_a, n_route[a], length[a], max_tasks[a], max_distance[a], 0.0)
            and _allowed(size_b, new_b, n_route[b], length[b], max_tasks[b], max_distance[b], 0.0)
            and _pair_better(new_a, new_b, length[a], length[b], 0.0)):
        return False
    seq[a, 1:size_a + 1] = buf_a[:size_a]
    seq[b, 1:size_b + 1] = buf_b[:size_b]
    n_route[a], n_route[b] = size_a, size_b
    _refresh_route(a, seq, n_route, length, fwd, route_of, pos_of, D, n_tasks)
    _refresh_route(b, seq, n_route, length, fwd, route_of, pos_of, D, n_tasks)
    return True


@njit(cache=True)
def _improve_route(r, seq, n_route, length, fwd, route_of, pos_of, buf, D, n_tasks):
    """Or-opt and 2-opt inside route ``r`` until neither shortens it; the number of moves made.

    Or-opt moves ``seq[r, f:f+k]`` (k up to ``MAX_SEGMENT``, order kept) to another gap; 2-opt reverses
    ``seq[r, i:j+1]``, priced on the reversed arcs since the matrices may be asymmetric. A move is made
    when the exact length of the new route is shorter.
    """
    moves = 0
    while True:
        n = n_route[r]
        old = length[r]
        found = False
        for k in range(1, MAX_SEGMENT + 1):
            for f in range(1, n - k + 2):
                first, last = seq[r, f], seq[r, f + k - 1]
                before, after = seq[r, f - 1], seq[r, f + k]
                gain = D[before, first] + D[last, after] - D[before, after]
                for g in range(1, n + 2):
                    if f <= g <= f + k:
                        continue
                    x, y = seq[r, g - 1], seq[r, g]
                    if D[x, first] + D[last, y] - D[x, y] < gain - EPS_M:
                        size = 0
                        for m in range(1, n + 2):
                            if m == g:
                                for t in range(k):
                                    buf[size] = seq[r, f + t]
                                    size += 1
                            if m <= n and (m < f or m >= f + k):
                                buf[size] = seq[r, m]
                                size += 1
                        if exact_route_length(n_tasks + r, buf, n, D) < old:
                            found = True
                            break
                if found:
                    break
            if found:
                break
        if not found:
            for i in range(1, n):
                before = seq[r, i - 1]
                forward = backward = 0.0
                for j in range(i + 1, n + 1):
                    forward += D[seq[r, j - 1], seq[r, j]]
                    backward += D[seq[r, j], seq[r, j - 1]]
                    after = seq[r, j + 1]
                    delta = (D[before, seq[r, j]] + D[seq[r, i], after] + backward - forward
                             - D[before, seq[r, i]] - D[seq[r, j], after])
                    if delta < -EPS_M:
                        for m in range(1, n + 1):
                            buf[m - 1] = seq[r, i + j - m] if i <= m <= j else seq[r, m]
                        if exact_route_length(n_tasks + r, buf, n, D) < old:
                            found = True
                            break
                if found:
                    break
        if not found:
            return moves
        seq[r, 1:n + 1] = buf[:n]
        moves += 1
        _refresh_route(r, seq, n_route, length, fwd, route_of, pos_of, D, n_tasks)


@njit(cache=True)
def _local_search(dirty, seq, n_route, length, fwd, route_of, pos_of, near_task, near_depot, buf_a, buf_b, D,
                  max_tasks, max_distance, n_tasks, focus):
    """Improve until no dirty route within ``focus`` of the largest has an improving move, longest first.

    A route is clean once neither its own moves nor its best move with another route improve; a move
    dirties the routes it changes. Routes shorter than ``focus`` times the largest are left as they are
    (``focus = 0``: every route). Returns the number of moves made.
    """
    moves = 0
    while True:
        r = -1
        for robot in range(len(dirty)):
            if dirty[robot] and (r < 0 or length[robot] > length[r]):
                r = robot
        if r < 0 or length[r] < focus * length.max():
            return moves
        moves += _improve_route(r, seq, n_route, length, fwd, route_of, pos_of, buf_a, D, n_tasks)
        kind, a, b, p, k, q = _best_inter(r, seq, n_route, length, fwd, route_of, pos_of, near_task, near_depot,
                                          D, max_tasks, max_distance, n_tasks)
        if kind >= 0 and _commit_pair(kind, a, b, p, k, q, seq, n_route, length, fwd, route_of, pos_of, buf_a,
                                      buf_b, D, max_tasks, max_distance, n_tasks):
            moves += 1
            dirty[a] = dirty[b] = True
        else:
            dirty[r] = False


@njit(cache=True)
def _ruin_recreate(seq, n_route, length, fwd, route_of, pos_of, near_task, dirty, removed, D, max_tasks,
                   max_distance, n_tasks, noise):
    """Perturbation: take out a random task of the longest route and its nearest tasks, then reinsert them.

    Tasks go back one by one, in random order, where the largest route stays lowest, then where the
    detour, priced up to ``noise`` higher at random, is shortest, within ``max_tasks`` and
    ``max_distance``. False when a task fits nowhere (the
    caller restores the current solution). Marks every changed route dirty.
    """
    n_robots = len(n_route)
    capacity = seq.shape[1] - 2
    longest = 0
    for robot in range(1, n_robots):
        if length[robot] > length[longest]:
            longest = robot
    if n_route[longest] == 0:
        return False
    seed_task = seq[longest, 1 + np.random.randint(n_route[longest])]
    n_removed = min(np.random.randint(RUIN_MIN, RUIN_MAX + 1), near_task.shape[1] + 1)
    removed[0] = seed_task
    for t in range(n_removed - 1):
        removed[t + 1] = near_task[seed_task, t]
    for t in range(n_removed):
        robot, at = route_of[removed[t]], pos_of[removed[t]]
        n = n_route[robot]
        for m in range(at, n + 1):
            seq[robot, m] = seq[robot, m + 1]
        n_route[robot] = n - 1
        dirty[robot] = True
        _refresh_route(robot, seq, n_route, length, fwd, route_of, pos_of, D, n_tasks)
    for t in range(n_removed - 1, 0, -1):
        other = np.random.randint(t + 1)
        removed[t], removed[other] = removed[other], removed[t]
    for t in range(n_removed):
        task = removed[t]
        top = length.max()
        best_robot, best_at = -1, 0
        best_top, best_detour = math.inf, math.inf
        for robot in range(n_robots):
            n = n_route[robot]
            if n >= max_tasks[robot] or n >= capacity:
                continue
            for g in range(1, n + 2):
                x, y = seq[robot, g - 1], seq[robot, g]
                detour = D[x, task] + D[task, y] - D[x, y]
                if length[robot] + detour > max_distance[robot]:
                    continue
                grown = max(top, length[robot] + detour)
                priced = detour * (1.0 + noise * np.random.random())
                if grown < best_top or (grown == best_top and priced < best_detour):
                    best_robot, best_at, best_top, best_detour = robot, g, grown, priced
        if best_robot < 0:
            return False
        n = n_route[best_robot]
        for m in range(n + 1, best_at - 1, -1):
            seq[best_robot, m + 1] = seq[best_robot, m]
        seq[best_robot, best_at] = task
        n_route[best_robot] = n + 1
        dirty[best_robot] = True
        _refresh_route(best_robot, seq, n_route, length, fwd, route_of, pos_of, D, n_tasks)
    return True


@njit(cache=True)
def _descending(lengths, out):
    """``lengths`` sorted from the longest down into ``out`` (insertion sort: a few dozen routes)."""
    for i in range(len(lengths)):
        value = lengths[i]
        pos = i
        while pos > 0 and out[pos - 1] < value:
            out[pos] = out[pos - 1]
            pos -= 1
        out[pos] = value


@njit(cache=True)
def _sorted_below(candidate, reference, or_equal, a, b):
    """Lengths sorted from the longest down: ``candidate`` lexicographically below ``reference`` (or equal).

    ``a`` and ``b`` are scratch arrays of the same size.
    """
    _descending(candidate, a)
    _descending(reference, b)
    for i in range(len(a)):
        if a[i] != b[i]:
            return a[i] < b[i]
    return or_equal


@njit(cache=True)
def _now_s():
    """``time.perf_counter()`` from inside a kernel (seconds)."""
    with objmode(now="float64"):
        now = time.perf_counter()
    return now


@njit(cache=True)
def search_routes(routes, n_route, D, near_task, near_depot, max_tasks, max_distance, iterations, stop_at_s, seed,
            start_focus, focus, noise):
    """Iterated local search from ``routes`` / ``n_route`` (overwritten in place with the best found).

    Or-opt and 2-opt in every route, a local search of the routes within ``start_focus`` of the
    largest, then up to ``iterations`` rounds of ruin-and-recreate plus a local search of the routes
    within ``focus`` of the largest, stopped early at ``stop_at_s`` (``time.perf_counter`` seconds,
    looked at every ``CLOCK_EVERY`` rounds). Returns (rounds, moves made, perturbations kept,
    improvements of the best, stopped by the clock).
    """
    np.random.seed(seed)
    n_robots, capacity = routes.shape
    n_tasks = len(near_task)
    seq = np.zeros((n_robots, capacity + 2), dtype=np.int64)
    length = np.zeros(n_robots)
    fwd = np.zeros((n_robots, capacity + 2))
    route_of = np.zeros(n_tasks, dtype=np.int64)
    pos_of = np.zeros(n_tasks, dtype=np.int64)
    for robot in range(n_robots):
        seq[robot, 1:n_route[robot] + 1] = routes[robot, :n_route[robot]]
        _refresh_route(robot, seq, n_route, length, fwd, route_of, pos_of, D, n_tasks)
    buf_a = np.empty(2 * capacity, dtype=np.int64)
    buf_b = np.empty(2 * capacity, dtype=np.int64)
    removed = np.empty(RUIN_MAX, dtype=np.int64)
    dirty = np.ones(n_robots, dtype=np.bool_)
    moves = 0
    for robot in range(n_robots):
        moves += _improve_route(robot, seq, n_route, length, fwd, route_of, pos_of, buf_a, D, n_tasks)
    moves += _local_search(dirty, seq, n_route, length, fwd, route_of, pos_of, near_task, near_depot, buf_a, buf_b,
                           D, max_tasks, max_distance, n_tasks, start_focus)
    cur_seq, cur_n, cur_length = seq.copy(), n_route.copy(), length.copy()
    cur_fwd, cur_route_of, cur_pos_of = fwd.copy(), route_of.copy(), pos_of.copy()
    best_seq, best_n, best_length = seq.copy(), n_route.copy(), length.copy()
    scratch_a, scratch_b = np.empty(n_robots), np.empty(n_robots)
    rounds = kept = improved = 0
    timed_out = False
    while rounds < iterations:
        if rounds % CLOCK_EVERY == 0 and _now_s() >= stop_at_s:
            timed_out = True
            break
        rounds += 1
        dirty[:] = False
        if _ruin_recreate(seq, n_route, length, fwd, route_of, pos_of, near_task, dirty, removed, D, max_tasks,
                          max_distance, n_tasks, noise):
            moves += _local_search(dirty, seq, n_route, length, fwd, route_of, pos_of, near_task, near_depot, buf_a,
                                   buf_b, D, max_tasks, max_distance, n_tasks, focus)
            if _sorted_below(length, cur_length, True, scratch_a, scratch_b):
                kept += 1
                cur_seq[:] = seq
                cur_n[:] = n_route
                cur_length[:] = length
                cur_fwd[:] = fwd
                cur_route_of[:] = route_of
                cur_pos_of[:] = pos_of
                if _sorted_below(length, best_length, False, scratch_a, scratch_b):
                    improved += 1
                    best_seq[:] = seq
                    best_n[:] = n_route
                    best_length[:] = length
                continue
        seq[:] = cur_seq
        n_route[:] = cur_n
        length[:] = cur_length
        fwd[:] = cur_fwd
        route_of[:] = cur_route_of
        pos_of[:] = cur_pos_of
    for robot in range(n_robots):
        n_route[robot] = best_n[robot]
        routes[robot, :best_n[robot]] = best_seq[robot, 1:best_n[robot] + 1]
    return rounds, moves, kept, improved, timed_out


@dataclass(frozen=True)
class AuctionLSSettings:
    """Every option of ``auction-ls``.

    Attributes
    ----------
    iterations : perturbation rounds; ``None`` means ``DEFAULT_ITERATIONS`` without a search budget (the
        rounds alone stop the search, deterministically) and no round limit with one.
    neighbours : nearest tasks each task's moves between routes consider.
    """

    iterations: int | None = None
    neighbours: int = NEIGHBOURS


class AuctionLSSolver(TaskSolverBase):
    """``auction-ls``: the default auction's routes improved by a min-max local search (module docstring).

    Built as ``AuctionLSSolver(**settings)``, any field of :class:`AuctionLSSettings` replaced. The same
    seed gives the same routes whenever the rounds, not the clock, end the search.
    """

    name = "auction-ls"
    anytime = True  # a search budget extends the search; the default stops by rounds
    roles = ("improver",)
    profiles = {"default": AuctionLSSettings()}

    def __init__(self, **settings) -> None:
        super().__init__(**settings)
        iterations, neighbours = self.settings.iterations, self.settings.neighbours
        if iterations is not None and (isinstance(iterations, bool) or not isinstance(iterations, int)
                                       or iterations < 0):
            raise InputError(f"{self.name}: iterations: expected a non-negative integer, got {iterations!r}")
        if isinstance(neighbours, bool) or not isinstance(neighbours, int) or neighbours < 1:
            raise InputError(f"{self.name}: neighbours: expected a positive integer, got {neighbours!r}")
        self.iterations = iterations
        self.neighbours = neighbours
        self._auction = AuctionSolver()

    def solve(self, problem: Problem, *, stop: StoppingRule = StoppingRule(), seed: int = 0) -> Solution:
        """Auction, then the search; routes only (evaluate them with :func:`mrtpp.core.problem.evaluate`).

        The search ends after its rounds, or at ``stop``'s deadline (its budget, else the usable share of its
        limit), whichever comes first (module docstring); ``outcome.stopped_by`` says which.
        """
        deadline = stop.start()
        start = self._auction.solve(problem, stop=stop, seed=seed)
        if self.iterations is not None:
            rounds = self.iterations
        else:
            rounds = DEFAULT_ITERATIONS if deadline.budget_s is None else UNLIMITED
        capacity = max(int(min(problem.max_tasks.max(), problem.n_tasks)), max(len(r) for r in start.routes))
        routes = np.zeros((problem.n_robots, capacity), dtype=np.int64)
        n_route = np.array([len(route) for route in start.routes], dtype=np.int64)
        for robot, route in enumerate(start.routes):
            routes[robot, :len(route)] = route
        near_task, near_depot = neighbour_lists(problem.C_t + problem.C_t.T, problem.C_rt.T + problem.C_tr,
                                                 min(self.neighbours, problem.n_tasks - 1),
                                                 min(NEAR_DEPOTS, problem.n_robots))
        done, moves, kept, improved, timed_out = search_routes(
            routes, n_route, joined_matrix(problem), near_task, near_depot, problem.max_tasks, problem.max_distance,
            rounds, deadline.stop_at, seed % 2**32, START_FOCUS, FOCUS, NOISE)
        info = {"start": "auction", "start_largest_m": evaluate(problem, start).max_distance_m,
                "iterations": int(done), "moves_accepted": int(moves), "perturbations_kept": int(kept),
                "best_improvements": int(improved), "seed": seed}
        return Solution([routes[robot, :n_route[robot]].tolist() for robot in range(problem.n_robots)], info,
                        Outcome(deadline.reason if timed_out else StopReason.ITERATIONS))

    def warm_up(self) -> None:
        """Load or compile the auction's kernels and the search's."""
        self._auction.warm_up()
        AuctionLSSolver(iterations=2).solve(warm_up_problem())
