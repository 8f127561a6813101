"""CBBA baseline of Table I (Section V): the consensus-based bundle algorithm of Choi, Brunet and How (2009).

Every round has the algorithm's two phases, for all robots at once (synchronous rounds over a fully
connected network):

1. **Bundle building.** Robot ``i`` keeps a bundle (tasks in the order it added them) and a path (the
   same tasks in visiting order). While the bundle holds fewer than ``max_tasks[i]`` tasks it scores
   every task not in it by the best marginal gain of inserting it anywhere in the path, with the path
   score ``sum over its tasks of discount ** (arrival distance / distance_unit)`` (arrival distance
   along the path from the depot, as in the paper's ``lambda ** distance`` reward), and adds the best
   task it outbids: a gain above its current view ``y[i, j]`` of the winning bid (equal bids go to the
   lower robot id). It records itself as the winner ``z[i, j] = i`` with bid ``y[i, j]``.
2. **Consensus.** Every robot receives every other robot's winning bids ``y``, winners ``z`` and time
   stamps ``s`` (``s[k, m]`` = the round in which ``k`` last heard from ``m``) and applies the
   update / reset / leave rules of the paper's Table 1 task by task. A robot outbid on a task of its
   bundle drops that task and every task it added after it; its own winning bids on those later tasks
   are reset (they were conditioned on the lost one).

The rounds stop when one changes nothing (converged: every robot agrees on every winner), or at the
usable share of the time limit, or after ``max_rounds``. Routes are the paths. The score is the
time-discounted reward for which CBBA converges when the costs obey the triangle inequality; on costs
that break it (OVS matrices do, slightly) the rounds may cycle (not seen on the paper's T100R10 OVS
example: converged in 17 rounds), and a run stopped before convergence
returns its paths as they are (``info["converged"] = False``), duplicates included. CBBA applies no
distance limit (as the released code). It uses no randomness; ``seed`` is recorded only.

Kernels are numba (``@njit(cache=True)``), like the proposed auction, so times compare algorithms.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np
from numba import njit

from baselines.tasks.limits import Deadline
from mrtpp.problem import Problem, Solution

NONE = -1  # no winner


@dataclass(frozen=True)
class CBBASettings:
    """Every option of the CBBA adapter.

    Attributes
    ----------
    max_rounds : stop after this many rounds even without convergence (``None``: only the time limit).
    """

    max_rounds: int | None = None


@njit(cache=True)
def _outbids(gain, mine, y_view, z_view):
    """Does a bid ``gain`` by robot ``mine`` beat the winning bid ``y_view`` held by ``z_view``?"""
    if gain > y_view:
        return True
    return gain == y_view and z_view != NONE and mine < z_view


@njit(cache=True)
def _build_bundle(i, capacity, bundle, n_bundle, path, n_path, y, z, held, C_rt, C_t, rate, arrive, suffix):
    """Phase 1 for robot ``i``: add outbidding tasks at their best insertion until full or none is left.

    Returns True when a task was added. ``arrive`` and ``suffix`` are scratch rows of length
    ``capacity + 1``. Gain of inserting ``j`` before path position ``n``: its own reward plus, for the
    tasks after it, their rewards times ``discount ** (detour / unit) - 1``, O(1) per position from the
    suffix sums of the path's rewards.
    """
    n_tasks = C_t.shape[0]
    added = False
    while n_bundle[i] < capacity:
        length = n_path[i]
        travelled = 0.0
        for n in range(length):
            task = path[i, n]
            travelled += C_rt[i, task] if n == 0 else C_t[path[i, n - 1], task]
            arrive[n] = travelled
        suffix[length] = 0.0
        for n in range(length - 1, -1, -1):
            suffix[n] = suffix[n + 1] + math.exp(rate * arrive[n])
        best_gain = -1.0
        best_task = NONE
        best_at = 0
        for j in range(n_tasks):
            if held[i, j]:
                continue
            gain_j = -math.inf
            at_j = 0
            for n in range(length + 1):
                if n == 0:
                    reach = C_rt[i, j]
                else:
                    reach = arrive[n - 1] + C_t[path[i, n - 1], j]
                gain = math.exp(rate * reach)
                if n < length:
                    after = path[i, n]
                    old_leg = C_rt[i, after] if n == 0 else C_t[path[i, n - 1], after]
                    new_legs = (C_rt[i, j] if n == 0 else C_t[path[i, n - 1], j]) + C_t[j, after]
                    gain += suffix[n] * (math.exp(rate * (new_legs - old_leg)) - 1.0)
                if gain > gain_j:
                    gain_j = gain
                    at_j = n
            if _outbids(gain_j, i, y[i, j], z[i, j]) and gain_j > best_gain:
                best_gain = gain_j
                best_task = j
                best_at = at_j
        if best_task == NONE:
            break
        for n in range(length, best_at, -1):
            path[i, n] = path[i, n - 1]
        path[i, best_at] = best_task
        n_path[i] = length + 1
        bundle[i, n_bundle[i]] = best_task
        n_bundle[i] += 1
        held[i, best_task] = True
        y[i, best_task] = best_gain
        z[i, best_task] = i
        added = True
    return added


@njit(cache=True)
def _receive(i, k, j, y_k, z_k, s_k, y, z, s_i):
    """Table 1 of Choi et al. (2009): receiver ``i`` updates its view of task ``j`` from sender ``k``.

    ``y_k, z_k, s_k`` are what ``k`` sent (its bid view, winner view, time stamps); ``y[i, j]``,
    ``z[i, j]`` and ``s_i`` are the receiver's current state. Update copies ``k``'s view, reset clears it.
    """
    y_i = y[i, j]
    z_i = z[i, j]
    update = False
    reset = False
    if z_k == k:
        if z_i == i:
            update = _outbids(y_k, z_k, y_i, z_i)
        elif z_i == k or z_i == NONE:
            update = True
        else:
            update = s_k[z_i] > s_i[z_i] or _outbids(y_k, z_k, y_i, z_i)
    elif z_k == i:
        if z_i == k:
            reset = True
        elif z_i != i and z_i != NONE:
            reset = s_k[z_i] > s_i[z_i]
    elif z_k != NONE:
        m = z_k
        newer_m = s_k[m] > s_i[m]
        if z_i == i:
            update = newer_m and _outbids(y_k, z_k, y_i, z_i)
        elif z_i == k:
            update = newer_m
            reset = not newer_m
        elif z_i == m or z_i == NONE:
            update = newer_m
        else:
            newer_n = s_k[z_i] > s_i[z_i]
            if newer_m and newer_n:
                update = True
            elif newer_m and _outbids(y_k, z_k, y_i, z_i):
                update = True
            elif newer_n and s_i[m] > s_k[m]:
                reset = True
    else:
        if z_i == k:
            update = True
        elif z_i != i and z_i != NONE:
            update = s_k[z_i] > s_i[z_i]
    if update:
        y[i, j] = y_k
        z[i, j] = z_k
    elif reset:
        y[i, j] = 0.0
        z[i, j] = NONE


@njit(cache=True)
def _consensus(y, z, s, now):
    """Phase 2 over a fully connected network: every robot hears every other one's snapshot."""
    n_robots, n_tasks = y.shape
    for k in range(n_robots):
        s[k, k] = now
    sent_y = y.copy()
    sent_z = z.copy()
    sent_s = s.copy()
    for i in range(n_robots):
        for k in range(n_robots):
            if k == i:
                continue
            for j in range(n_tasks):
                _receive(i, k, j, sent_y[k, j], sent_z[k, j], sent_s[k], y, z, s[i])
            for m in range(n_robots):
                if m != i and sent_s[k, m] > s[i, m]:
                    s[i, m] = sent_s[k, m]
            s[i, k] = now


@njit(cache=True)
def _release(i, bundle, n_bundle, path, n_path, y, z, held):
    """Drop the first bundle task robot ``i`` lost and everything it added after (resetting those bids)."""
    cut = -1
    for n in range(n_bundle[i]):
        if z[i, bundle[i, n]] != i:
            cut = n
            break
    if cut < 0:
        return False
    for n in range(cut, n_bundle[i]):
        task = bundle[i, n]
        held[i, task] = False
        if n > cut and z[i, task] == i:
            y[i, task] = 0.0
            z[i, task] = NONE
    n_bundle[i] = cut
    kept = 0
    for n in range(n_path[i]):
        if held[i, path[i, n]]:
            path[i, kept] = path[i, n]
            kept += 1
    n_path[i] = kept
    return True


@njit(cache=True)
def cbba_round(now, capacity, bundle, n_bundle, path, n_path, y, z, s, held, C_rt, C_t, rate):
    """One synchronous CBBA round (bundle building, consensus, release); True if anything changed."""
    n_robots = y.shape[0]
    width = bundle.shape[1] + 1
    arrive = np.empty(width)
    suffix = np.empty(width)
    changed = False
    for i in range(n_robots):
        if _build_bundle(i, capacity[i], bundle, n_bundle, path, n_path, y, z, held, C_rt, C_t, rate, arrive, suffix):
            changed = True
    before_y = y.copy()
    before_z = z.copy()
    _consensus(y, z, s, now)
    if (before_z != z).any() or (before_y != y).any():
        changed = True
    for i in range(n_robots):
        if _release(i, bundle, n_bundle, path, n_path, y, z, held):
            changed = True
    return changed


@dataclass
class _State:
    capacity: np.ndarray
    bundle: np.ndarray
    n_bundle: np.ndarray
    path: np.ndarray
    n_path: np.ndarray
    y: np.ndarray
    z: np.ndarray
    s: np.ndarray
    held: np.ndarray

    @classmethod
    def empty(cls, problem: Problem) -> "_State":
        R, T = problem.n_robots, problem.n_tasks
        capacity = np.minimum(problem.max_tasks, T).astype(np.int64)
        width = int(capacity.max())
        return cls(capacity, np.zeros((R, width), np.int64), np.zeros(R, np.int64), np.zeros((R, width), np.int64),
                   np.zeros(R, np.int64), np.zeros((R, T)), np.full((R, T), NONE, np.int64),
                   np.zeros((R, R), np.int64), np.zeros((R, T), np.bool_))


class CBBASolver:
    """``cbba``: consensus-based bundle algorithm, full connectivity, until convergence or the limit."""

    name = "cbba"

    def __init__(self, **settings) -> None:
        self.settings = replace(CBBASettings(), **settings)
        self.params = asdict(self.settings)

    def warm_up(self) -> None:
        """Compile the numba kernels on a two-robot, three-task problem."""
        points = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
        C_t = np.hypot(*(points[:, None, :] - points[None, :, :]).transpose(2, 0, 1))
        problem = Problem.from_matrices("warm-up", points[:2], points, C_t[:2], C_t, C_t[:, :2], max_tasks=2)
        self.solve(problem, time_limit=60.0, seed=0)

    def solve(self, problem: Problem, *, time_limit: float, seed: int) -> Solution:
        """Run CBBA rounds until convergence, ``max_rounds`` or the usable share of ``time_limit``.

        Parameters
        ----------
        problem : the instance (``max_tasks`` is the bundle length; ``max_distance`` is not used).
        time_limit : failure limit in seconds.
        seed : recorded only (CBBA is deterministic).
        """
        deadline = Deadline.begin(time_limit)
        state = _State.empty(problem)
        rate = math.log(problem.discount) / problem.distance_unit
        rounds = 0
        stopped_by = "converged"
        while True:
            rounds += 1
            changed = cbba_round(rounds, state.capacity, state.bundle, state.n_bundle, state.path, state.n_path,
                                 state.y, state.z, state.s, state.held, problem.C_rt, problem.C_t, rate)
            if not changed:
                break
            if deadline.expired():
                stopped_by = deadline.reason
                break
            if self.settings.max_rounds is not None and rounds >= self.settings.max_rounds:
                stopped_by = "max_rounds"
                break
        routes = [state.path[i, : state.n_path[i]].tolist() for i in range(problem.n_robots)]
        info = {**self.params, "rounds": rounds, "converged": stopped_by == "converged", "stopped_by": stopped_by,
                "seed": seed}
        return Solution(routes, info)
