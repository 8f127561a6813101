"""The proposed task planner: auctions with the memory-aware strategy (Section IV-B, Algorithm 2).

Every robot bids for the unallocated task with the highest marginal reward of equation (3),
``lambda ** (l_temp / unit)``, where ``l_temp`` is its remembered route length plus one leg (O(1) per
bid); a bid whose route plus the way back to the depot would exceed ``D_max`` is multiplied by 0.1
(Algorithm 2, lines 12-13). Conflicts are settled by the LRCA consensus of [8]: the highest bid wins,
unless a close competitor for the same task already has a route whose straight-line drawing crosses
the winner's new leg and handing the task over (with the rest of the crossed route) shortens both
routes together; then the competitor wins.

The kernels here (lazy bid refresh, consensus with its crossover review, allocation) take the bid rule
as an argument, so the LRCA baseline (``baselines/tasks/lrca.py``) runs the very same loop with its
O(|route|) marginal gain.

``compat="default"`` is the method done right; ``compat="reference"`` reproduces the authors' released
implementation step by step (``docs/reference-mode.md``, 'Auction'). They differ in:

- bids: default bids are always fresh; reference robots whose choice was taken bid the stored, possibly
  stale score of their next candidate;
- capacity: a default robot at ``max_tasks`` never bids and a crossover never pushes a robot over it;
  reference robots can win with a stale bid beyond ``max_tasks``;
- the review's winner: default appends the task that won; reference appends its own re-evaluated
  choice, which may be another task;
- ``D_max``: default applies Algorithm 2 (x0.1 when ``l_temp + C_tr[j, i] > D_max``); reference only
  when ``D_max < 1000 m``, replacing the bid by 0.001;
- the review's lengths: default uses metres throughout; reference adds the first leg in kilometres to
  task legs in metres;
- lazy re-scoring: default keeps a priority queue per robot and rescores only its top until a fresh
  score leads (all candidates after a route got shorter); reference rescores the first candidate and,
  if it falls below the stored second, rescores and re-sorts all;
- ties: default prefers the lower task id; reference keeps NumPy's default ``argsort`` order of the
  negated scores (not stable);
- units: default works on the matrices in metres; reference on kilometres rounded to 5 decimals.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from numba import njit, objmode, types

from mrtpp.problem import Problem, Solution
from mrtpp.solver import COMPAT_MODES, OVER_LIMIT_FACTOR, CompatSettings, TaskSolverBase, check_compat, warm_up_problem

REVIEW_BID_GAP = 0.024  # a competitor within this bid of the winner is reviewed (LRCA [8])
REFERENCE_OVER_LIMIT_BID = 0.001  # released code, only when D_max < 1000 m
REFERENCE_LIMIT_THRESHOLD_M = 1000.0
REFERENCE_OK, REFERENCE_OVERFLOW, REFERENCE_CRASH = 0, 1, 2  # status of a reference-mode run

_F2 = types.Array(types.float64, 2, "C", readonly=True)
_F1 = types.Array(types.float64, 1, "C", readonly=True)
_I1 = types.Array(types.int64, 1, "C", readonly=True)
_ROUTE = types.Array(types.int64, 1, "C")
_ROUTES = types.Array(types.int64, 2, "C")
_COUNTS = types.Array(types.int64, 1, "C")

BID_SIGNATURE = types.float64(types.int64, types.int64, _ROUTE, types.int64, types.float64,
                              _F2, _F2, _F2, types.float64, types.float64, types.float64)
"""``bid(robot, task, route, n_route, route_length, C_rt, C_t, C_tr, max_distance, discount, unit)``."""

_RUN_SIGNATURE = types.UniTuple(types.int64, 3)(types.FunctionType(BID_SIGNATURE), _F2, _F2, _F2, _F2, _F2,
                                                 _I1, _F1, types.float64, types.float64, _ROUTES, _COUNTS)


@njit(BID_SIGNATURE, cache=True)
def memory_aware_bid(robot, task, route, n_route, route_length, C_rt, C_t, C_tr, max_distance, discount, unit):
    """Algorithm 2: the bid of ``robot`` for ``task`` from its remembered route length, O(1).

    ``l_temp`` is the route length plus the leg from the last task (or the depot) to ``task``; the bid
    is ``discount ** (l_temp / unit)``, times 0.1 when ``l_temp + C_tr[task, robot] > max_distance``.
    """
    if n_route == 0:
        length = C_rt[robot, task]
    else:
        length = route_length + C_t[route[n_route - 1], task]
    bid = discount ** (length / unit)
    if length + C_tr[task, robot] > max_distance:
        bid *= OVER_LIMIT_FACTOR
    return bid


@njit(BID_SIGNATURE, cache=True)
def reference_memory_aware_bid(robot, task, route, n_route, route_length, C_rt, C_t, C_tr, max_distance,
                               discount, unit):
    """The released bid: matrices and ``route_length`` in units, ``D_max`` used only below 1000 m."""
    if n_route == 0:
        length = route_length + C_rt[robot, task]
    else:
        length = route_length + C_t[route[n_route - 1], task]
    bid = discount ** length
    if length * unit + C_tr[task, robot] * unit > max_distance and max_distance < REFERENCE_LIMIT_THRESHOLD_M:
        bid = REFERENCE_OVER_LIMIT_BID
    return bid


@njit(cache=True)
def _route_length(robot, route, n_route, C_rt, C_t):
    """Depot to the last task along ``route[:n_route]``, summed leg by leg from the depot (no return)."""
    length = 0.0
    if n_route > 0:
        length += C_rt[robot, route[0]]
        for k in range(n_route - 1):
            length += C_t[route[k], route[k + 1]]
    return length


@njit(cache=True)
def _segments_cross(ax, ay, bx, by, cx, cy, dx, dy):
    """Closed test: segment a-b touches or crosses segment c-d (bounding boxes, then cross products)."""
    if max(ax, bx) >= min(cx, dx) and max(cx, dx) >= min(ax, bx) \
            and max(ay, by) >= min(cy, dy) and max(cy, dy) >= min(ay, by):
        side_c = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay)
        side_d = (bx - ax) * (dy - ay) - (dx - ax) * (by - ay)
        side_a = (dx - cx) * (ay - cy) - (ax - cx) * (dy - cy)
        side_b = (dx - cx) * (by - cy) - (bx - cx) * (dy - cy)
        return side_c * side_d <= 0.0 and side_a * side_b <= 0.0
    return False


@njit(cache=True)
def _straight_length(depot, task_xy, head, n_head, tail, lo, hi, extra, reference, unit):
    """Straight-line length of ``head[:n_head] + tail[lo:hi] + [extra]`` (no extra if ``extra < 0``).

    Default: metres. Reference: the first leg rounded to 0.01 mm and divided by ``unit`` (kilometres),
    the task-to-task legs in metres, as the released review adds them.
    """
    length = 0.0
    previous = -1
    n_tail = hi - lo
    for q in range(n_head + n_tail + (1 if extra >= 0 else 0)):
        if q < n_head:
            task = head[q]
        elif q < n_head + n_tail:
            task = tail[lo + q - n_head]
        else:
            task = extra
        if previous < 0:
            dx, dy = task_xy[task, 0] - depot[0], task_xy[task, 1] - depot[1]
        else:
            dx, dy = task_xy[task, 0] - task_xy[previous, 0], task_xy[task, 1] - task_xy[previous, 1]
        leg = math.sqrt(dx * dx + dy * dy)
        if reference and previous < 0:
            leg = np.rint(leg * 1e5) / 1e5 / unit
        length += leg
        previous = task
    return length


@njit(cache=True)
def _review(top, task, msg_task, msg_bid, routes, n_route, robot_xy, task_xy, max_tasks, reference, unit):
    """LRCA's crossover review of the winning proposal ``(top, task)``.

    The competitor is the highest other bidder for ``task`` (ties: lower id) with at least one task and
    a bid within ``REVIEW_BID_GAP`` of the winner. If the straight segment from the winner's last task
    (or depot) to ``task`` crosses a leg ``k`` of the competitor's straight-line route, the swap gives
    the winner ``route(top) + route(b)[k:]`` and the competitor ``route(b)[:k] + [task]``; it is made
    when it shortens the two straight-line routes together (default: only if the winner stays within
    ``max_tasks``). Returns ``(b, k)`` for a swap, else ``(-1, -1)``.
    """
    partner = -1
    for robot in range(len(msg_task)):
        if robot != top and msg_task[robot] == task and n_route[robot] > 0 \
                and msg_bid[top] - msg_bid[robot] < REVIEW_BID_GAP \
                and (partner < 0 or msg_bid[robot] > msg_bid[partner]):
            partner = robot
    if partner < 0:
        return -1, -1
    n_top, n_partner = n_route[top], n_route[partner]
    start = task_xy[routes[top, n_top - 1]] if n_top > 0 else robot_xy[top]
    goal = task_xy[task]
    crossing = -1
    for leg in range(n_partner):
        leg_start = robot_xy[partner] if leg == 0 else task_xy[routes[partner, leg - 1]]
        leg_end = task_xy[routes[partner, leg]]
        if _segments_cross(start[0], start[1], goal[0], goal[1], leg_start[0], leg_start[1], leg_end[0], leg_end[1]):
            crossing = leg
            break
    if crossing < 0:
        return -1, -1
    if not reference and n_top + n_partner - crossing > max_tasks[top]:
        return -1, -1
    top_route, partner_route = routes[top], routes[partner]
    before = (_straight_length(robot_xy[top], task_xy, top_route, n_top, top_route, 0, 0, task, reference, unit)
              + _straight_length(robot_xy[partner], task_xy, partner_route, n_partner, partner_route, 0, 0, -1,
                                 reference, unit))
    after = (_straight_length(robot_xy[top], task_xy, top_route, n_top, partner_route, crossing, n_partner, -1,
                              reference, unit)
             + _straight_length(robot_xy[partner], task_xy, partner_route, crossing, partner_route, 0, 0, task,
                                reference, unit))
    if after < before:
        return partner, crossing
    return -1, -1


@njit(cache=True)
def _hand_over(top, partner, crossing, routes, n_route):
    """Move ``routes[partner][crossing:]`` to the end of ``routes[top]``; False if it does not fit."""
    tail = n_route[partner] - crossing
    if n_route[top] + tail > routes.shape[1]:
        return False
    routes[top, n_route[top]:n_route[top] + tail] = routes[partner, crossing:n_route[partner]]
    n_route[top] += tail
    n_route[partner] = crossing
    return True


@njit(cache=True)
def _ahead(score_a, task_a, score_b, task_b):
    """Queue order: higher score first, lower task id on ties."""
    return score_a > score_b or (score_a == score_b and task_a < task_b)


@njit(cache=True)
def _sift_down(task, score, version, size, pos):
    moving_task, moving_score, moving_version = task[pos], score[pos], version[pos]
    while True:
        child = 2 * pos + 1
        if child >= size:
            break
        if child + 1 < size and _ahead(score[child + 1], task[child + 1], score[child], task[child]):
            child += 1
        if not _ahead(score[child], task[child], moving_score, moving_task):
            break
        task[pos], score[pos], version[pos] = task[child], score[child], version[child]
        pos = child
    task[pos], score[pos], version[pos] = moving_task, moving_score, moving_version


@njit(cache=True)
def _refresh(bid, robot, queue_task, queue_score, queue_version, queue_size, rebuild, version, assigned,
             routes, n_route, route_length, C_rt, C_t, C_tr, max_tasks, max_distance, discount, unit,
             choice, best_bid):
    """Lazy re-scoring (default mode): set ``choice[robot]`` / ``best_bid[robot]`` to a fresh best bid.

    Each robot keeps a max-queue of (score, task, route version). Taken tasks are dropped from the top;
    a top scored for an older route is rescored (O(1) with the memory-aware bid) and sifted down, until
    a fresh score leads: scores only fall as a route grows, so it is the best. After a route got
    shorter (``rebuild``) every free task is rescored. No bid (-1) at ``max_tasks`` or with no task left.
    Returns the number of bids computed.
    """
    choice[robot] = -1
    best_bid[robot] = -1.0
    if n_route[robot] >= max_tasks[robot]:
        return 0
    task, score, stamp = queue_task[robot], queue_score[robot], queue_version[robot]
    route = routes[robot]
    computed = 0
    if rebuild[robot]:
        size = 0
        for j in range(len(assigned)):
            if not assigned[j]:
                task[size] = j
                score[size] = bid(robot, j, route, n_route[robot], route_length[robot], C_rt, C_t, C_tr,
                                  max_distance[robot], discount, unit)
                stamp[size] = version[robot]
                size += 1
        computed += size
        for pos in range(size // 2 - 1, -1, -1):
            _sift_down(task, score, stamp, size, pos)
        queue_size[robot] = size
        rebuild[robot] = False
    size = queue_size[robot]
    while True:
        while size > 0 and assigned[task[0]]:
            size -= 1
            task[0], score[0], stamp[0] = task[size], score[size], stamp[size]
            _sift_down(task, score, stamp, size, 0)
        if size == 0:
            break
        if stamp[0] == version[robot]:
            choice[robot] = task[0]
            best_bid[robot] = score[0]
            break
        score[0] = bid(robot, task[0], route, n_route[robot], route_length[robot], C_rt, C_t, C_tr,
                       max_distance[robot], discount, unit)
        stamp[0] = version[robot]
        computed += 1
        _sift_down(task, score, stamp, size, 0)
    queue_size[robot] = size
    return computed


@njit(_RUN_SIGNATURE, cache=True)
def _run_default(bid, C_rt, C_t, C_tr, robot_xy, task_xy, max_tasks, max_distance, discount, unit, routes, n_route):
    """Auction rounds until every task is assigned or no robot can bid (default mode).

    One round: every robot whose bid is out of date refreshes it lazily; the highest bid (ties: lower
    robot id) wins unless the crossover review hands its task to a competitor; the winner appends the
    task. Fills ``routes`` / ``n_route``; returns (rounds, crossovers, bids computed).
    """
    n_robots, n_tasks = C_rt.shape
    queue_task = np.empty((n_robots, n_tasks), dtype=np.int64)
    queue_score = np.empty((n_robots, n_tasks))
    queue_version = np.empty((n_robots, n_tasks), dtype=np.int64)
    queue_size = np.zeros(n_robots, dtype=np.int64)
    rebuild = np.ones(n_robots, dtype=np.bool_)
    stale = np.ones(n_robots, dtype=np.bool_)
    version = np.zeros(n_robots, dtype=np.int64)
    route_length = np.zeros(n_robots)
    choice = np.full(n_robots, -1, dtype=np.int64)
    best_bid = np.full(n_robots, -1.0)
    assigned = np.zeros(n_tasks, dtype=np.bool_)
    rounds = crossovers = computed = 0
    for _ in range(n_tasks):
        for robot in range(n_robots):
            if stale[robot]:
                computed += _refresh(bid, robot, queue_task, queue_score, queue_version, queue_size, rebuild,
                                     version, assigned, routes, n_route, route_length, C_rt, C_t, C_tr, max_tasks,
                                     max_distance, discount, unit, choice, best_bid)
                stale[robot] = False
        top = -1
        for robot in range(n_robots):
            if choice[robot] >= 0 and (top < 0 or best_bid[robot] > best_bid[top]):
                top = robot
        if top < 0:
            break
        task = choice[top]
        winner = top
        partner, crossing = _review(top, task, choice, best_bid, routes, n_route, robot_xy, task_xy, max_tasks,
                                    False, unit)
        if partner >= 0 and _hand_over(top, partner, crossing, routes, n_route):
            for robot in (top, partner):
                route_length[robot] = _route_length(robot, routes[robot], n_route[robot], C_rt, C_t)
                version[robot] += 1
                stale[robot] = True
            rebuild[partner] = True
            winner = partner
            crossovers += 1
        n = n_route[winner]
        route_length[winner] += C_rt[winner, task] if n == 0 else C_t[routes[winner, n - 1], task]
        routes[winner, n] = task
        n_route[winner] = n + 1
        version[winner] += 1
        assigned[task] = True
        for robot in range(n_robots):
            if choice[robot] == task or robot == winner:
                stale[robot] = True
        rounds += 1
    return rounds, crossovers, computed


@njit(cache=True)
def _numpy_descending_order(scores):
    """NumPy's default ``argsort`` of the negated scores, exactly as the released code sorts."""
    with objmode(order="intp[::1]"):
        order = np.ascontiguousarray(np.argsort(-scores))
    return order


@njit(cache=True)
def _rescore_all(bid, robot, cand, cand_score, n_cand, routes, n_route, route_length, C_rt, C_t, C_tr,
                 max_distance, discount, unit):
    """Released re-sort: rescore every candidate in its current order, then order by NumPy's argsort."""
    n = n_cand[robot]
    fresh = np.empty(n)
    for q in range(n):
        fresh[q] = bid(robot, cand[robot, q], routes[robot], n_route[robot], route_length[robot], C_rt, C_t,
                       C_tr, max_distance[robot], discount, unit)
    order = _numpy_descending_order(fresh)
    tasks = cand[robot, :n].copy()
    for q in range(n):
        cand[robot, q] = tasks[order[q]]
        cand_score[robot, q] = fresh[order[q]]


@njit(cache=True)
def _reference_refresh(bid, robot, cand, cand_score, n_cand, routes, n_route, route_length, C_rt, C_t, C_tr,
                       max_tasks, max_distance, discount, unit, choice, best_bid):
    """Released lazy update: only for a robot whose bid was reset to 0, below ``max_tasks``.

    The first candidate is rescored; it becomes the bid if it is the only one or not below the stored
    (possibly stale) score of the second; otherwise all are rescored and re-sorted and it repeats. The
    released code would spin forever on a fresh score of exactly 0.0; here that score is taken.
    """
    if n_cand[robot] == 0 or n_route[robot] >= max_tasks[robot]:
        return
    while best_bid[robot] == 0.0:
        first = bid(robot, cand[robot, 0], routes[robot], n_route[robot], route_length[robot], C_rt, C_t, C_tr,
                    max_distance[robot], discount, unit)
        if n_cand[robot] == 1 or first >= cand_score[robot, 1]:
            best_bid[robot] = first
            choice[robot] = cand[robot, 0]
            if first == 0.0:
                return
        else:
            _rescore_all(bid, robot, cand, cand_score, n_cand, routes, n_route, route_length, C_rt, C_t, C_tr,
                         max_distance, discount, unit)


@njit(cache=True)
def _drop_candidate(robot, task, cand, cand_score, n_cand):
    """Remove ``task`` from the robot's ordered candidates; its former position, or -1 if absent."""
    n = n_cand[robot]
    for q in range(n):
        if cand[robot, q] == task:
            cand[robot, q:n - 1] = cand[robot, q + 1:n].copy()
            cand_score[robot, q:n - 1] = cand_score[robot, q + 1:n].copy()
            n_cand[robot] = n - 1
            return q
    return -1


@njit(_RUN_SIGNATURE, cache=True)
def _run_reference(bid, C_rt, C_t, C_tr, robot_xy, task_xy, max_tasks, max_distance, discount, unit, routes,
                   n_route):
    """The released auction loop, step by step (``docs/reference-mode.md``, 'Auction: reference mode').

    Besides each robot's own route, the released consensus keeps an ``assigned`` list per robot that
    every robot updates identically; the review reads it, and it can drift from the routes when the
    review's winner appends its own choice instead of the reviewed task. Returns (rounds, crossovers,
    status): status 1 if a route outgrew its buffer, 2 where the released code raises (the winner's own
    choice is no longer among its candidates).
    """
    n_robots, n_tasks = C_rt.shape
    capacity = routes.shape[1]
    cand = np.empty((n_robots, n_tasks), dtype=np.int64)
    cand_score = np.empty((n_robots, n_tasks))
    n_cand = np.full(n_robots, n_tasks, dtype=np.int64)
    listed = np.empty((n_robots, capacity), dtype=np.int64)
    n_listed = np.zeros(n_robots, dtype=np.int64)
    route_length = np.zeros(n_robots)
    choice = np.zeros(n_robots, dtype=np.int64)
    best_bid = np.zeros(n_robots)
    converged = np.zeros(n_robots, dtype=np.bool_)
    for robot in range(n_robots):
        cand[robot] = np.arange(n_tasks)
        _rescore_all(bid, robot, cand, cand_score, n_cand, routes, n_route, route_length, C_rt, C_t, C_tr,
                     max_distance, discount, unit)
        choice[robot] = cand[robot, 0]
        best_bid[robot] = cand_score[robot, 0]
    rounds = crossovers = 0
    while True:
        rounds += 1
        for robot in range(n_robots):
            _reference_refresh(bid, robot, cand, cand_score, n_cand, routes, n_route, route_length, C_rt, C_t,
                               C_tr, max_tasks, max_distance, discount, unit, choice, best_bid)
        msg_task = choice.copy()
        msg_bid = best_bid.copy()
        top = 0
        for robot in range(1, n_robots):
            if msg_bid[robot] > msg_bid[top]:
                top = robot
        task = msg_task[top]
        winner = top
        partner, crossing = _review(top, task, msg_task, msg_bid, listed, n_listed, robot_xy, task_xy, max_tasks,
                                    True, unit)
        if partner >= 0:
            if not _hand_over(top, partner, crossing, listed, n_listed):
                return rounds, crossovers, REFERENCE_OVERFLOW
            for robot in (top, partner):
                n_route[robot] = n_listed[robot]
                routes[robot, :n_listed[robot]] = listed[robot, :n_listed[robot]]
                route_length[robot] = _route_length(robot, routes[robot], n_route[robot], C_rt, C_t)
                best_bid[robot] = 0.0
                _reference_refresh(bid, robot, cand, cand_score, n_cand, routes, n_route, route_length, C_rt, C_t,
                                   C_tr, max_tasks, max_distance, discount, unit, choice, best_bid)
            winner = partner
            crossovers += 1
        if n_listed[winner] >= capacity:
            return rounds, crossovers, REFERENCE_OVERFLOW
        listed[winner, n_listed[winner]] = task
        n_listed[winner] += 1
        for robot in range(n_robots):
            if robot == winner:
                own = choice[robot]
                n = n_route[robot]
                if _drop_candidate(robot, own, cand, cand_score, n_cand) < 0:
                    return rounds, crossovers, REFERENCE_CRASH
                if n >= capacity:
                    return rounds, crossovers, REFERENCE_OVERFLOW
                routes[robot, n] = own
                n_route[robot] = n + 1
                best_bid[robot] = 0.0
                route_length[robot] += C_rt[robot, own] if n == 0 else C_t[routes[robot, n - 1], own]
                if n_cand[robot] == 0:
                    converged[robot] = True
            else:
                position = _drop_candidate(robot, task, cand, cand_score, n_cand)
                if position >= 0:
                    if n_cand[robot] == 0:
                        converged[robot] = True
                    elif position == 0:
                        choice[robot] = cand[robot, 0]
                        best_bid[robot] = cand_score[robot, 0]
        if n_route.sum() == n_tasks or converged.all():
            return rounds, crossovers, REFERENCE_OK


def _read_only(array: np.ndarray) -> np.ndarray:
    view = np.ascontiguousarray(array).view()
    view.flags.writeable = False
    return view


def run_auction(problem: Problem, default_bid: Callable[..., float], reference_bid: Callable[..., float],
                compat: str) -> Solution:
    """Run the consensus loop with a bid rule (``BID_SIGNATURE``), in ``default`` or ``reference`` mode.

    Shared by the proposed solver and the LRCA baseline, which differ only in their bid rules.
    Reference mode works, like the released code, on the matrices in ``distance_unit`` rounded to 5
    decimals, and its bid rule receives lengths in those units.
    """
    reference = check_compat("auction loop", compat) == "reference"
    unit = problem.distance_unit
    if reference:
        C_rt, C_t, C_tr = (_read_only(np.rint(m / unit * 1e5) / 1e5)  # units, rounded as released
                           for m in (problem.C_rt, problem.C_t, problem.C_tr))
        capacity = 2 * problem.n_tasks
        run, bid = _run_reference, reference_bid
    else:
        C_rt, C_t, C_tr = problem.C_rt, problem.C_t, problem.C_tr
        capacity = int(min(problem.max_tasks.max(), problem.n_tasks))
        run, bid = _run_default, default_bid
    routes = np.zeros((problem.n_robots, capacity), dtype=np.int64)
    n_route = np.zeros(problem.n_robots, dtype=np.int64)
    rounds, crossovers, last = run(bid, C_rt, C_t, C_tr, _read_only(problem.robots), _read_only(problem.tasks),
                                    _read_only(problem.max_tasks), _read_only(problem.max_distance),
                                    float(problem.discount), float(unit), routes, n_route)
    if reference and last == REFERENCE_OVERFLOW:
        raise RuntimeError(f"{problem.name}: a reference-mode route outgrew {capacity} entries")
    if reference and last == REFERENCE_CRASH:
        raise RuntimeError(f"{problem.name}: the released code fails here (a winner without its own choice)")
    info = {"compat": compat, "rounds": int(rounds), "crossovers": int(crossovers)}
    if not reference:
        info["bids_computed"] = int(last)
    return Solution([routes[robot, :n_route[robot]].tolist() for robot in range(problem.n_robots)], info)


class AuctionSolver(TaskSolverBase):
    """The proposed method (Section IV-B): memory-aware auction with the LRCA consensus.

    Parameters
    ----------
    compat : ``"default"`` (the method done right) or ``"reference"`` (the released code's routes).

    The result is deterministic; ``time_limit`` and ``seed`` are accepted for the
    :class:`~mrtpp.solver.TaskSolver` protocol (a solve takes milliseconds).
    """

    name = "auction"
    compat_modes = COMPAT_MODES
    profiles = {"default": CompatSettings()}

    def __init__(self, compat: str = "default", **settings) -> None:
        super().__init__(compat=compat, **settings)  # any other setting is an unknown one
        self.compat = self.settings.compat

    def solve(self, problem: Problem, *, time_limit: float = math.inf, seed: int = 0) -> Solution:
        """Assign and order every task; routes only (evaluate them with :func:`mrtpp.problem.evaluate`)."""
        return run_auction(problem, memory_aware_bid, reference_memory_aware_bid, self.compat)

    def warm_up(self) -> None:
        """Load or compile the kernels of this mode."""
        self.solve(warm_up_problem())
