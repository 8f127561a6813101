"""The proposed task planner: auctions with the memory-aware strategy (Section IV-B, Algorithm 2).

Every robot bids for the unallocated task with the highest marginal reward of equation (3),
``lambda ** (l_temp / unit)``, where ``l_temp`` is its remembered route length plus one leg (O(1) per
bid); a bid whose route plus the way back to the depot would exceed ``D_max`` is multiplied by 0.1
(Algorithm 2, lines 12-13). Conflicts are settled by the LRCA consensus of [8]: the highest bid wins,
unless a close competitor for the same task already has a route whose straight-line drawing crosses
the winner's new leg and handing the task over (with the rest of the crossed route) shortens both
routes together; then the competitor wins.

The kernels here (lazy bid refresh, consensus with its crossover review, allocation) take the bid rule
as an argument, so the LRCA baseline (``mrtpp/baselines/tasks/lrca.py``) runs the very same loop with its
O(|route|) marginal gain.

Work per round. A bid depends on the bidding robot's own route and the task, nothing else, so an
assignment changes the winner's bids (two robots' after a crossover) and removes one task: only the
robots whose choice was that task have to bid again. Default mode keeps everything else
(:mod:`mrtpp.methods.auction_bids`): each robot reads its candidates from the front of a list of the free tasks
sorted by stored bid (sorted in O(T) when built; a task taken meanwhile is skipped, a stale bid is
rescored into a small heap), a tournament tree over the robots' bids names the round's winner, and
per task a list of the robots choosing it gives the review's competitors and the robots to refresh.
A round then costs O(k log R) besides the bids it recomputes (k: the robots that chose its task)
instead of several passes over all robots, and each robot's refresh skips taken tasks in O(1) instead
of O(log T) heap pops. The routes, ties included, and the bids computed (``info["bids_computed"]``)
are those of the loop that visits every robot every round. The run stays Theta(R T): every robot
scores every task once, and again every free one after a crossover shortens its route. Measured on
the exact matrices of the perf instances, CPU-time medians of 9 to 11 interleaved runs on a shared
2-core machine: T200R20 0.74 -> 0.78 ms, T500R50 4.2 -> 4.2 ms, T2000R200 103 -> 58 ms, T5000R500
860 -> 335 ms (39%); fitted growth T^2.21 -> T^1.89 over these four sizes. Reference mode marks a
dropped candidate instead of shifting the robot's row, O(1) amortised instead of O(T) per robot and
round: T2000R200 0.94 -> 0.35 s, T5000R500 15.9 -> 3.6 s; its full re-sorts remain.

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
- lazy re-scoring: default keeps each robot's candidates in stored-bid order and rescores only the best
  one until a fresh score leads (all candidates after a route got shorter); reference rescores the first
  candidate and, if it falls below the stored second, rescores and re-sorts all;
- ties: default prefers the lower task id; reference keeps NumPy's default ``argsort`` order of the
  negated scores (not stable);
- units: default works on the matrices in metres; reference on kilometres rounded to 5 decimals.
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple

import numpy as np
from numba import njit, objmode, types

from mrtpp.methods.auction_bids import choose, new_candidates, new_choosers, new_leader, refresh, take_choosers, update_leader
from mrtpp.core.kernels import typed
from mrtpp.core.problem import Problem, Solution
from mrtpp.core.solver import COMPAT_MODES, OVER_LIMIT_FACTOR, CompatSettings, TaskSolverBase, check_compat, warm_up_problem
from mrtpp.core.stopping import StoppingRule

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


@njit(cache=True)  # compiled for BID_SIGNATURE when first run (run_auction)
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


@njit(cache=True)  # compiled for BID_SIGNATURE when first run (run_auction)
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


@njit(cache=True, inline="always")
def _closer_competitor(robot, partner, top, msg_bid, n_route):
    """Whether ``robot`` (another robot with the winner's choice) beats ``partner`` as the review's competitor.

    It needs at least one task and a bid within ``REVIEW_BID_GAP`` of the winner's; the higher bid is
    the competitor, the lower robot id on ties (``partner < 0``: none yet).
    """
    return robot != top and n_route[robot] > 0 and msg_bid[top] - msg_bid[robot] < REVIEW_BID_GAP \
        and (partner < 0 or msg_bid[robot] > msg_bid[partner]
             or (msg_bid[robot] == msg_bid[partner] and robot < partner))


@njit(cache=True)
def _crossing(top, partner, task, routes, n_route, robot_xy, task_xy, max_tasks, reference, unit):
    """LRCA's crossover test of the winning proposal ``(top, task)`` against the competitor ``partner``.

    If the straight segment from the winner's last task (or depot) to ``task`` crosses a leg ``k`` of
    the competitor's straight-line route, the swap gives the winner ``route(top) + route(partner)[k:]``
    and the competitor ``route(partner)[:k] + [task]``; it is made when it shortens the two straight-line
    routes together (default: only if the winner stays within ``max_tasks``). Returns ``k`` for a swap,
    else -1.
    """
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
        return -1
    if not reference and n_top + n_partner - crossing > max_tasks[top]:
        return -1
    top_route, partner_route = routes[top], routes[partner]
    before = (_straight_length(robot_xy[top], task_xy, top_route, n_top, top_route, 0, 0, task, reference, unit)
              + _straight_length(robot_xy[partner], task_xy, partner_route, n_partner, partner_route, 0, 0, -1,
                                 reference, unit))
    after = (_straight_length(robot_xy[top], task_xy, top_route, n_top, partner_route, crossing, n_partner, -1,
                              reference, unit)
             + _straight_length(robot_xy[partner], task_xy, partner_route, crossing, partner_route, 0, 0, task,
                                reference, unit))
    return crossing if after < before else -1


@njit(cache=True)
def _review(top, task, msg_task, msg_bid, routes, n_route, robot_xy, task_xy, max_tasks, reference, unit):
    """LRCA's crossover review of the winning proposal ``(top, task)`` from every robot's message.

    The competitor is the highest other bidder for ``task`` (:func:`_closer_competitor`), the swap the
    one :func:`_crossing` finds. Returns ``(competitor, k)`` for a swap, else ``(-1, -1)``.
    """
    partner = -1
    for robot in range(len(msg_task)):
        if msg_task[robot] == task and _closer_competitor(robot, partner, top, msg_bid, n_route):
            partner = robot
    if partner < 0:
        return -1, -1
    crossing = _crossing(top, partner, task, routes, n_route, robot_xy, task_xy, max_tasks, reference, unit)
    return (partner, crossing) if crossing >= 0 else (-1, -1)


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


@njit(cache=True)  # compiled for _RUN_SIGNATURE when first run (run_auction)
def _run_default(bid, C_rt, C_t, C_tr, robot_xy, task_xy, max_tasks, max_distance, discount, unit, routes, n_route):
    """Auction rounds until every task is assigned or no robot can bid (default mode).

    One round: the robots whose choice was assigned in the last round (at first every robot) refresh
    their bids lazily; the highest bid (ties: lower robot id) wins unless the crossover review, among
    the other robots with the same choice, hands its task to a competitor; the winner appends the task.
    Fills ``routes`` / ``n_route``; returns (rounds, crossovers, bids computed).
    """
    n_robots, n_tasks = C_rt.shape
    candidates = new_candidates(n_robots, n_tasks)
    leader = new_leader(n_robots)
    leader_tree = leader.tree
    choosers = new_choosers(n_robots, n_tasks)
    chooser_first, chooser_after = choosers.first, choosers.after
    rebuild = np.ones(n_robots, dtype=np.bool_)
    stale = np.arange(n_robots)
    n_stale = n_robots
    version = np.zeros(n_robots, dtype=np.int64)
    route_length = np.zeros(n_robots)
    choice = np.full(n_robots, -1, dtype=np.int64)
    best_bid = np.full(n_robots, -1.0)
    assigned = np.zeros(n_tasks, dtype=np.bool_)
    rounds = crossovers = computed = 0
    for _ in range(n_tasks):
        for s in range(n_stale):
            robot = stale[s]
            computed += refresh(bid, robot, candidates, rebuild, version, assigned, routes, n_route, route_length,
                                C_rt, C_t, C_tr, max_tasks, max_distance, discount, unit, choice, best_bid)
            if choice[robot] >= 0:
                choose(choosers, choice[robot], robot)
            update_leader(leader, robot, choice, best_bid)
        top = leader_tree[1]
        if top < 0:
            break
        task = choice[top]
        winner = top
        partner = -1
        robot = chooser_first[task]
        while robot >= 0:
            if _closer_competitor(robot, partner, top, best_bid, n_route):
                partner = robot
            robot = chooser_after[robot]
        crossing = -1
        if partner >= 0:
            crossing = _crossing(top, partner, task, routes, n_route, robot_xy, task_xy, max_tasks, False, unit)
        if crossing >= 0 and _hand_over(top, partner, crossing, routes, n_route):
            for robot in (top, partner):
                route_length[robot] = _route_length(robot, routes[robot], n_route[robot], C_rt, C_t)
                version[robot] += 1
            rebuild[partner] = True
            winner = partner
            crossovers += 1
        n = n_route[winner]
        route_length[winner] += C_rt[winner, task] if n == 0 else C_t[routes[winner, n - 1], task]
        routes[winner, n] = task
        n_route[winner] = n + 1
        version[winner] += 1
        assigned[task] = True
        n_stale = take_choosers(choosers, task, stale)  # the winner (and a crossover's pair) among them
        rounds += 1
    return rounds, crossovers, computed


class ReleasedCandidates(NamedTuple):
    """The released code's ordered candidates of every robot, with dropped tasks marked, not shifted out.

    Robot ``r``'s candidates, in the released order, are the entries of ``task[r, first[r]:end[r]]``
    (bids in ``score``) that are ``alive``, ``count[r]`` of them; ``position[r, j]`` is task ``j``'s
    index there, or -1. A row is compacted before a re-sort and when it holds more dropped entries than
    live ones, so a drop costs O(1) amortised instead of a shift of the row.
    """

    task: np.ndarray
    score: np.ndarray
    count: np.ndarray
    first: np.ndarray
    end: np.ndarray
    alive: np.ndarray
    position: np.ndarray


@njit(cache=True)
def _released_candidates(n_robots, n_tasks):
    """Every task a candidate of every robot, in task order (the released code then sorts them)."""
    tasks = np.empty((n_robots, n_tasks), dtype=np.int64)
    for robot in range(n_robots):
        tasks[robot] = np.arange(n_tasks)
    return ReleasedCandidates(tasks, np.zeros((n_robots, n_tasks)), np.full(n_robots, n_tasks, dtype=np.int64),
                              np.zeros(n_robots, dtype=np.int64), np.full(n_robots, n_tasks, dtype=np.int64),
                              np.ones((n_robots, n_tasks), dtype=np.bool_), tasks.copy())


@njit(cache=True)
def _first_alive(c, robot):
    """Index of the robot's first candidate (it has one)."""
    alive = c.alive[robot]
    q = c.first[robot]
    while not alive[q]:
        q += 1
    c.first[robot] = q
    return q


@njit(cache=True)
def _second_alive(c, robot):
    """Index of the robot's second candidate (it has two)."""
    alive = c.alive[robot]
    q = _first_alive(c, robot) + 1
    while not alive[q]:
        q += 1
    return q


@njit(cache=True)
def _compact(c, robot):
    """Move the robot's candidates, in order, to the front of its row."""
    tasks, scores, alive, position = c.task[robot], c.score[robot], c.alive[robot], c.position[robot]
    n = 0
    for q in range(c.first[robot], c.end[robot]):
        if alive[q]:
            task = tasks[q]
            tasks[n], scores[n], alive[n] = task, scores[q], True
            position[task] = n
            n += 1
    alive[n:c.end[robot]] = False
    c.first[robot], c.end[robot] = 0, n


@njit(cache=True)
def _numpy_descending_order(scores):
    """NumPy's default ``argsort`` of the negated scores, exactly as the released code sorts."""
    with objmode(order="intp[::1]"):
        order = np.ascontiguousarray(np.argsort(-scores))
    return order


@njit(cache=True)
def _rescore_all(bid, robot, c, routes, n_route, route_length, C_rt, C_t, C_tr, max_distance, discount, unit):
    """Released re-sort: rescore every candidate in its current order, then order by NumPy's argsort."""
    _compact(c, robot)
    n = c.count[robot]
    route, candidates, scores, position = routes[robot], c.task[robot], c.score[robot], c.position[robot]
    fresh = np.empty(n)
    for q in range(n):
        fresh[q] = bid(robot, candidates[q], route, n_route[robot], route_length[robot], C_rt, C_t, C_tr,
                       max_distance[robot], discount, unit)
    order = _numpy_descending_order(fresh)
    tasks = candidates[:n].copy()
    for q in range(n):
        task = tasks[order[q]]
        candidates[q], scores[q] = task, fresh[order[q]]
        position[task] = q


@njit(cache=True)
def _reference_refresh(bid, robot, c, routes, n_route, route_length, C_rt, C_t, C_tr, max_tasks, max_distance,
                       discount, unit, choice, best_bid):
    """Released lazy update: only for a robot whose bid was reset to 0, below ``max_tasks``.

    The first candidate is rescored; it becomes the bid if it is the only one or not below the stored
    (possibly stale) score of the second; otherwise all are rescored and re-sorted and it repeats. The
    released code would spin forever on a fresh score of exactly 0.0; here that score is taken.
    """
    if c.count[robot] == 0 or n_route[robot] >= max_tasks[robot]:
        return
    while best_bid[robot] == 0.0:
        head = _first_alive(c, robot)
        first = bid(robot, c.task[robot, head], routes[robot], n_route[robot], route_length[robot], C_rt, C_t,
                    C_tr, max_distance[robot], discount, unit)
        if c.count[robot] == 1 or first >= c.score[robot, _second_alive(c, robot)]:
            best_bid[robot] = first
            choice[robot] = c.task[robot, head]
            if first == 0.0:
                return
        else:
            _rescore_all(bid, robot, c, routes, n_route, route_length, C_rt, C_t, C_tr, max_distance, discount,
                         unit)


@njit(cache=True)
def _drop_candidate(robot, task, c):
    """Remove ``task`` from the robot's candidates: 0 if it was the first, 1 if another, -1 if absent."""
    q = c.position[robot, task]
    if q < 0:
        return -1
    was_first = q == _first_alive(c, robot)
    c.alive[robot, q] = False
    c.position[robot, task] = -1
    c.count[robot] -= 1
    if c.end[robot] - c.first[robot] - c.count[robot] > c.count[robot]:
        _compact(c, robot)
    return 0 if was_first else 1


@njit(cache=True)  # compiled for _RUN_SIGNATURE when first run (run_auction)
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
    cand = _released_candidates(n_robots, n_tasks)
    listed = np.empty((n_robots, capacity), dtype=np.int64)
    n_listed = np.zeros(n_robots, dtype=np.int64)
    route_length = np.zeros(n_robots)
    choice = np.zeros(n_robots, dtype=np.int64)
    best_bid = np.zeros(n_robots)
    converged = np.zeros(n_robots, dtype=np.bool_)
    for robot in range(n_robots):
        _rescore_all(bid, robot, cand, routes, n_route, route_length, C_rt, C_t, C_tr, max_distance, discount, unit)
        choice[robot] = cand.task[robot, 0]
        best_bid[robot] = cand.score[robot, 0]
    rounds = crossovers = 0
    while True:
        rounds += 1
        for robot in range(n_robots):
            _reference_refresh(bid, robot, cand, routes, n_route, route_length, C_rt, C_t, C_tr, max_tasks,
                               max_distance, discount, unit, choice, best_bid)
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
                _reference_refresh(bid, robot, cand, routes, n_route, route_length, C_rt, C_t, C_tr, max_tasks,
                                   max_distance, discount, unit, choice, best_bid)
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
                if _drop_candidate(robot, own, cand) < 0:
                    return rounds, crossovers, REFERENCE_CRASH
                if n >= capacity:
                    return rounds, crossovers, REFERENCE_OVERFLOW
                routes[robot, n] = own
                n_route[robot] = n + 1
                best_bid[robot] = 0.0
                route_length[robot] += C_rt[robot, own] if n == 0 else C_t[routes[robot, n - 1], own]
                if cand.count[robot] == 0:
                    converged[robot] = True
            else:
                position = _drop_candidate(robot, task, cand)
                if position >= 0:
                    if cand.count[robot] == 0:
                        converged[robot] = True
                    elif position == 0:
                        head = _first_alive(cand, robot)
                        choice[robot] = cand.task[robot, head]
                        best_bid[robot] = cand.score[robot, head]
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
        run, bid = typed(_run_reference, _RUN_SIGNATURE), typed(reference_bid, BID_SIGNATURE)
    else:
        C_rt, C_t, C_tr = problem.C_rt, problem.C_t, problem.C_tr
        capacity = int(min(problem.max_tasks.max(), problem.n_tasks))
        run, bid = typed(_run_default, _RUN_SIGNATURE), typed(default_bid, BID_SIGNATURE)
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

    The result is deterministic; ``stop`` and ``seed`` are accepted for the
    :class:`~mrtpp.core.solver.TaskSolver` protocol (a solve takes milliseconds).
    """

    name = "auction"
    compat_modes = COMPAT_MODES
    roles = ("inflation-probe", "matrix-comparison")
    profiles = {"default": CompatSettings()}

    def __init__(self, compat: str = "default", **settings) -> None:
        super().__init__(compat=compat, **settings)  # any other setting is an unknown one
        self.compat = self.settings.compat

    def solve(self, problem: Problem, *, stop: StoppingRule = StoppingRule(), seed: int = 0) -> Solution:
        """Assign and order every task; routes only (evaluate them with :func:`mrtpp.core.problem.evaluate`)."""
        return run_auction(problem, memory_aware_bid, reference_memory_aware_bid, self.compat)

    def warm_up(self) -> None:
        """Load or compile the kernels of this mode."""
        self.solve(warm_up_problem())
