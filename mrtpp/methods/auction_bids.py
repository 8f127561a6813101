"""The bid bookkeeping of the default-mode auction rounds (Section IV-B, Algorithm 2; :mod:`mrtpp.methods.auction`).

A bid (``BID_SIGNATURE``) depends on the robot, its own route and the task, nothing else. So when a
round assigns a task, the bids that change are the winner's (its route grew; with a crossover, the two
routes involved) and every bid for that task (it is gone); a robot whose choice was another task keeps
its bid. The structures here let a round touch only those robots:

- :class:`Candidates`: per robot, the free tasks ordered by the bid stored for them when the robot last
  (re)built its list (one sort, O(T)), read from the front, plus a max-heap of the bids rescored since.
  :func:`refresh` is the lazy re-scoring on it: a task taken meanwhile is skipped in O(1) when it
  reaches the front, a stale bid at the front is rescored and moves to the heap;
- :class:`Leader`: a tournament tree over the robots' current bids, O(log R) per changed bid;
- :class:`Choosers`: for each task, the robots whose current choice it is (a linked list per task).

Orders are those of the plain loop: higher bid first, the lower task (robot) id on ties. The helpers
called for every refreshed robot are inlined into the round loop (``inline="always"``): as calls, each
would take and release a reference to every array it is passed, two dozen for :func:`refresh`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

_RADIX_BITS = 8
_RADIX_PASSES = 64 // _RADIX_BITS
_DIGIT_MASK = (1 << _RADIX_BITS) - 1
_INSERTION_MAX = 32  # a key range with more keys than this is radix-sorted
_LOW_BITS = np.int64(0x7FFFFFFFFFFFFFFF)
_SIGN_BIT = np.int64(-0x8000000000000000)
_TASK_BITS = 32
_TASK_MASK = (1 << _TASK_BITS) - 1

ENTRY = np.dtype([("score", np.float64), ("item", np.int64)])
"""A stored bid and its task; in the heap ``item`` also holds the route version, above ``_TASK_BITS``."""


class Candidates(NamedTuple):
    """Every robot's candidate tasks with their stored bids (arrays indexed by robot first).

    ``listed[r, head[r]:end[r]]`` are tasks in candidate order, all scored for route version
    ``built[r]``; ``heap[r, :heap_size[r]]`` is a max-heap of the tasks rescored since, each with the
    version its score belongs to. A free task is in exactly one of the two; taken ones are skipped.
    The last fields are the scratch of a (re)build: the bids in task order, sort keys and positions.
    """

    listed: np.ndarray
    head: np.ndarray
    end: np.ndarray
    built: np.ndarray
    heap: np.ndarray
    heap_size: np.ndarray
    scores: np.ndarray
    tasks: np.ndarray
    keys: np.ndarray
    order: np.ndarray
    range_start: np.ndarray
    digit_count: np.ndarray


class Leader(NamedTuple):
    """A tournament tree: ``tree[leaves + r]`` is robot ``r`` or -1 (no bid), ``tree[1]`` the best robot."""

    tree: np.ndarray
    leaves: int


class Choosers(NamedTuple):
    """``first[j]``: a robot whose choice is task ``j`` (or -1); ``after[r]``: the next such robot after ``r``."""

    first: np.ndarray
    after: np.ndarray


@njit(cache=True)
def new_candidates(n_robots, n_tasks):
    """Empty candidates for every robot; each robot builds its list at its first :func:`refresh`."""
    return Candidates(np.empty((n_robots, n_tasks), dtype=ENTRY), np.zeros(n_robots, dtype=np.int64),
                      np.zeros(n_robots, dtype=np.int64), np.zeros(n_robots, dtype=np.int64),
                      np.empty((n_robots, n_tasks), dtype=ENTRY), np.zeros(n_robots, dtype=np.int64),
                      np.empty(n_tasks), np.empty(n_tasks, dtype=np.int64), np.empty((2, n_tasks), dtype=np.int64),
                      np.empty((2, n_tasks), dtype=np.int64), np.empty(n_tasks + 1, dtype=np.int64),
                      np.empty((_RADIX_PASSES, 1 << _RADIX_BITS), dtype=np.int64))


@njit(cache=True)
def new_leader(n_robots):
    """A tree in which no robot bids."""
    leaves = 1
    while leaves < n_robots:
        leaves *= 2
    return Leader(np.full(2 * leaves, -1, dtype=np.int64), leaves)


@njit(cache=True)
def new_choosers(n_robots, n_tasks):
    """No robot chooses any task."""
    return Choosers(np.full(n_tasks, -1, dtype=np.int64), np.full(n_robots, -1, dtype=np.int64))


@njit(cache=True, inline="always")
def ahead(score_a, task_a, score_b, task_b):
    """Candidate order: higher score first, lower task id on ties."""
    return score_a > score_b or (score_a == score_b and task_a < task_b)


@njit(cache=True)
def _radix_sort(key, order, spare_key, spare_order, count, lo, hi):
    """Stable LSD radix sort of ``key[lo:hi]`` as unsigned integers, ``order`` alongside, in place.

    A pass on a byte that every key shares is skipped.
    """
    count[:, :] = 0
    for q in range(lo, hi):
        for p in range(_RADIX_PASSES):
            count[p, (key[q] >> (_RADIX_BITS * p)) & _DIGIT_MASK] += 1
    source_key, source_order, target_key, target_order = key, order, spare_key, spare_order
    in_spare = False
    for p in range(_RADIX_PASSES):
        shift = _RADIX_BITS * p
        digits = count[p]
        if digits[(key[lo] >> shift) & _DIGIT_MASK] == hi - lo:
            continue
        total = lo
        for d in range(1 << _RADIX_BITS):
            total, digits[d] = total + digits[d], total
        for q in range(lo, hi):
            d = (source_key[q] >> shift) & _DIGIT_MASK
            target_key[digits[d]] = source_key[q]
            target_order[digits[d]] = source_order[q]
            digits[d] += 1
        source_key, source_order, target_key, target_order = target_key, target_order, source_key, source_order
        in_spare = not in_spare
    if in_spare:
        key[lo:hi] = source_key[lo:hi]
        order[lo:hi] = source_order[lo:hi]


@njit(cache=True)
def _sort_positions(c, n):
    """Positions of ``c.scores[:n]`` by descending score, equal scores in position order; O(n) expected.

    Each score's bits, read as an integer and remapped, give a key whose unsigned order is the
    descending order of the scores (-0.0 counts as 0.0, as comparisons have it). One pass spreads the
    keys over ``n`` equal key ranges; a range is then sorted by insertion, or by radix sort if it holds
    more than ``_INSERTION_MAX`` keys, so the worst case is O(n) radix passes too. Returns the array
    (a row of ``c.order``) holding the positions.
    """
    scores = c.scores
    bits = scores.view(np.int64)
    unsorted, key = c.keys[0], c.keys[1]
    order, spare_order = c.order[0], c.order[1]
    low = high = 0
    for q in range(n):
        b = bits[q] if scores[q] != 0.0 else 0
        k = b ^ _LOW_BITS if b >= 0 else b
        unsorted[q] = k
        if q == 0 or (k ^ _SIGN_BIT) < (low ^ _SIGN_BIT):
            low = k
        if q == 0 or (k ^ _SIGN_BIT) > (high ^ _SIGN_BIT):
            high = k
    span = (high ^ _SIGN_BIT) - (low ^ _SIGN_BIT)  # negative when it wraps past 2**63
    if n == 0 or span < 0:
        for q in range(n):
            key[q], order[q] = unsorted[q], q
        _radix_sort(key, order, unsorted, spare_order, c.digit_count, 0, n)
        return order
    shift = 0
    while span >> shift >= n:
        shift += 1
    n_ranges = (span >> shift) + 1
    start = c.range_start
    start[:n_ranges + 1] = 0
    for q in range(n):
        start[((unsorted[q] - low) >> shift) + 1] += 1
    for r in range(n_ranges):
        start[r + 1] += start[r]
    cursor = spare_order
    cursor[:n_ranges] = start[:n_ranges]
    for q in range(n):
        r = (unsorted[q] - low) >> shift
        key[cursor[r]], order[cursor[r]] = unsorted[q], q
        cursor[r] += 1
    for r in range(n_ranges):
        lo, hi = start[r], start[r + 1]
        if hi - lo > _INSERTION_MAX:
            _radix_sort(key, order, unsorted, spare_order, c.digit_count, lo, hi)
            continue
        for q in range(lo + 1, hi):
            moving_key, moving_position = key[q], order[q]
            p = q
            while p > lo and (key[p - 1] ^ _SIGN_BIT) > (moving_key ^ _SIGN_BIT):
                key[p], order[p] = key[p - 1], order[p - 1]
                p -= 1
            key[p], order[p] = moving_key, moving_position
    return order


@njit(cache=True)
def _sift_down(heap, size, pos):
    score, item = heap[pos].score, heap[pos].item
    task = item & _TASK_MASK
    while True:
        child = 2 * pos + 1
        if child >= size:
            break
        if child + 1 < size and ahead(heap[child + 1].score, heap[child + 1].item & _TASK_MASK, heap[child].score,
                                      heap[child].item & _TASK_MASK):
            child += 1
        if not ahead(heap[child].score, heap[child].item & _TASK_MASK, score, task):
            break
        heap[pos].score, heap[pos].item = heap[child].score, heap[child].item
        pos = child
    heap[pos].score, heap[pos].item = score, item


@njit(cache=True)
def _push(heap, size, score, task, version):
    """Add ``task`` scored for route ``version`` to the heap of ``size`` entries (sift up)."""
    pos = size
    while pos > 0:
        parent = (pos - 1) // 2
        if not ahead(score, task, heap[parent].score, heap[parent].item & _TASK_MASK):
            break
        heap[pos].score, heap[pos].item = heap[parent].score, heap[parent].item
        pos = parent
    heap[pos].score, heap[pos].item = score, (version << _TASK_BITS) | task


@njit(cache=True)
def _build(bid, robot, c, assigned, route, n_route, route_length, C_rt, C_t, C_tr, max_distance, discount, unit):
    """Score every free task for the robot's route and list them in candidate order; returns their number.

    The robot's return legs are read in a pass of their own first: those reads overlap one another,
    while inside the bid loop each waits for its cache line (``C_tr`` is read down a column).
    """
    scores, tasks = c.scores, c.tasks
    n = 0
    for j in range(len(assigned)):
        if not assigned[j]:
            scores[n] = C_tr[j, robot]
            n += 1
    n = 0
    for j in range(len(assigned)):
        if not assigned[j]:
            tasks[n] = j
            scores[n] = bid(robot, j, route, n_route, route_length, C_rt, C_t, C_tr, max_distance, discount, unit)
            n += 1
    order = _sort_positions(c, n)
    listed = c.listed[robot]
    for q in range(n):
        listed[q].score, listed[q].item = scores[order[q]], tasks[order[q]]
    return n


@njit(cache=True, inline="always")
def refresh(bid, robot, c, rebuild, version, assigned, routes, n_route, route_length, C_rt, C_t, C_tr,
            max_tasks, max_distance, discount, unit, choice, best_bid):
    """Lazy re-scoring: set ``choice[robot]`` / ``best_bid[robot]`` to the robot's best bid once it is fresh.

    The best stored bid is the better of the list's first free task and the heap's top. One scored for
    an older route version is rescored (O(1) with the memory-aware bid) and goes to the heap, until a
    fresh bid leads: with the triangle inequality scores only fall as a route grows, so it is the best.
    After a route got shorter (``rebuild``) every free task is rescored and the list rebuilt. No bid
    (-1) at ``max_tasks`` or with no task left. Returns the number of bids computed.
    """
    choice[robot] = -1
    best_bid[robot] = -1.0
    if n_route[robot] >= max_tasks[robot]:
        return 0
    route, n, length, limit = routes[robot], n_route[robot], route_length[robot], max_distance[robot]
    current = version[robot]
    computed = 0
    if rebuild[robot]:
        computed = _build(bid, robot, c, assigned, route, n, length, C_rt, C_t, C_tr, limit, discount, unit)
        c.head[robot], c.end[robot], c.built[robot], c.heap_size[robot] = 0, computed, current, 0
        rebuild[robot] = False
    listed, heap = c.listed[robot], c.heap[robot]
    head, end, size = c.head[robot], c.end[robot], c.heap_size[robot]
    listed_fresh = c.built[robot] == current
    while True:
        while head < end and assigned[listed[head].item]:
            head += 1
        while size > 0 and assigned[heap[0].item & _TASK_MASK]:
            size -= 1
            heap[0].score, heap[0].item = heap[size].score, heap[size].item
            _sift_down(heap, size, 0)
        if head < end and (size == 0 or ahead(listed[head].score, listed[head].item, heap[0].score,
                                              heap[0].item & _TASK_MASK)):
            task = listed[head].item
            if listed_fresh:
                choice[robot], best_bid[robot] = task, listed[head].score
                break
            score = bid(robot, task, route, n, length, C_rt, C_t, C_tr, limit, discount, unit)
            _push(heap, size, score, task, current)
            size += 1
            head += 1
        elif size > 0:
            task = heap[0].item & _TASK_MASK
            if heap[0].item >> _TASK_BITS == current:
                choice[robot], best_bid[robot] = task, heap[0].score
                break
            heap[0].score = bid(robot, task, route, n, length, C_rt, C_t, C_tr, limit, discount, unit)
            heap[0].item = (current << _TASK_BITS) | task
            _sift_down(heap, size, 0)
        else:
            break
        computed += 1
    c.head[robot], c.heap_size[robot] = head, size
    return computed


@njit(cache=True, inline="always")
def _better(a, b, best_bid):
    """The robot with the higher bid, the lower id on ties; -1 is no robot."""
    if a < 0:
        return b
    if b < 0:
        return a
    if best_bid[b] > best_bid[a] or (best_bid[b] == best_bid[a] and b < a):
        return b
    return a


@njit(cache=True, inline="always")
def update_leader(leader, robot, choice, best_bid):
    """Enter ``robot``'s bid (none if ``choice[robot] < 0``) and replay its path to the root, O(log R)."""
    tree = leader.tree
    pos = leader.leaves + robot
    tree[pos] = robot if choice[robot] >= 0 else -1
    pos //= 2
    while pos >= 1:
        tree[pos] = _better(tree[2 * pos], tree[2 * pos + 1], best_bid)
        pos //= 2


@njit(cache=True, inline="always")
def choose(choosers, task, robot):
    """Record that ``robot``'s choice is now ``task``."""
    choosers.after[robot] = choosers.first[task]
    choosers.first[task] = robot


@njit(cache=True, inline="always")
def take_choosers(choosers, task, out):
    """Move the robots whose choice is ``task`` into ``out`` (its list is emptied); returns how many."""
    first, after = choosers.first, choosers.after
    count = 0
    robot = first[task]
    while robot >= 0:
        out[count] = robot
        count += 1
        robot = after[robot]
    first[task] = -1
    return count
