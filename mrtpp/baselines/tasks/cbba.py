"""CBBA baseline of Table I (Section V): the consensus-based bundle algorithm of Choi, Brunet and How (2009).

Every round has the algorithm's two phases, for all robots at once (synchronous rounds over a fully
connected network):

1. **Bundle building.** Robot ``i`` keeps a bundle (tasks in the order it added them) and a path (the
   same tasks in visiting order). While the bundle holds fewer than ``max_tasks[i]`` tasks it scores
   every task not in it by the best marginal gain of inserting it anywhere in the path, with the path
   score ``sum over its tasks of discount ** (arrival distance / distance_unit)`` (arrival distance
   along the path from the depot, as in the paper's ``lambda ** distance`` reward). Its bid on a task
   is that gain capped by its bids on the tasks already in its bundle (bid warping, below). It adds the
   task of highest gain among those whose bid beats its current view ``y[i, j]`` of the winning bid
   (equal bids go to the lower robot id) and records itself as the winner ``z[i, j] = i`` with its bid.
2. **Consensus.** Every robot receives every other robot's winning bids ``y``, winners ``z`` and time
   stamps ``s`` (``s[k, m]`` = the round in which ``k`` last heard from ``m``) and applies the
   update / reset / leave rules of the paper's Table 1 task by task. A robot outbid on a task of its
   bundle drops that task and every task it added after it; its own winning bids on those later tasks
   are reset (they were conditioned on the lost one).

The rounds stop when one changes nothing (converged: every robot agrees on every winner), when the
state repeats (below), at the deadline of the stopping rule (the usable share of the failure limit), or
after ``max_rounds``. Routes are the paths.

**Profiles.** ``cbba`` (paper profile) bids unwarped, as the released code (docs/reference-mode.md,
'Paper profiles of the baselines'); ``cbba-warped`` bids with the warping below and always converges.
Both keep the over-limit rule (last paragraph).

**A repeated state ends the run** (``stop_on_repeat``, on in both profiles). A round maps the bundles,
paths, winners and winning bids to the next ones; the time stamps add nothing, as after every round of
the fully connected network each equals the round number, so their comparisons come out the same in
every round. Once that state equals the state after an earlier round the rounds cycle forever and never
converge. Brent's cycle detection finds this exactly, keeping one earlier state: the run stops by
:attr:`~mrtpp.core.outcome.StopReason.REPEAT`, with the period ``cycle_rounds`` and the round
``repeat_round``; that, or the deadline reached unconverged, gives ``outcome.converged = False``, which
the benchmark scores as the paper scored CBBA's timeouts (the limit and the penalty distance). Measured on the 17
Table I trial-0 draws (OVS matrices; unwarped, over-limit rule on; process CPU time on this 2-core
machine under a load of 10 to 13): 6 repeat (T200R50, T200R90, T300R50, T450R50: period 4, seen in
round 67; T250R50: period 4, round 131; T200R70: period 8, round 135) after 1.7 to 6.9 s; the other 11
converge in 19 to 193 rounds (0.36 to 10.6 s), 12.17 to 12.81 km. No run needs the limit. With the
over-limit rule off (the released code) all 17 runs end the same way. The paper's CBBA ran 600 s on
nearly every instance: a rule that cycles is stopped here in seconds instead of being timed to 600 s,
and one that converges is not a timeout at all.

**Bid warping.** Choi et al. prove convergence for scores with diminishing marginal gains: adding tasks
to a bundle never raises the gain of another. Insertion gains keep that only while the costs obey the
triangle inequality. OVS matrices break it by hundreds of metres (asymmetric, shortcuts through a task),
so a task added late can be worth more than one added early; a robot outbid on the early one then drops
a higher bid than it lost, and the rounds cycle (seen: on a seeded T200R50 instance of the large map the
unwarped rule ran 71 136 rounds to a 120 s time limit and left two tasks unassigned; warped, it
converges in 22 rounds). The fix is the bid warping of Johnson, Ponda, Choi and How ("Improving the
efficiency of a decentralized tasking algorithm for UAV teams with asynchronous communications", 2010;
"Asynchronous decentralized task allocation for dynamic environments", 2011): the bid posted on a new
task is ``min(gain, y[i, k] for k in the bundle)``, so bids never rise along a bundle, which is what the
convergence proof needs, whatever the costs. A robot outbid then drops only bids no higher than the one
that beat it, so the winning bids, sorted highest first, rise lexicographically with every change and
cannot come back: the rounds end. The robot still picks by true gain; the cap changes only the bid it
posts and which tasks that bid wins. ``bid_warping=False`` runs the unwarped rule of Choi et al. On the
exact-distance fixtures the cap changes a handful of additions and none of the routes. On the Table I
trial-0 draws ``cbba-warped`` converges in 15 to 35 rounds, 12.18 to 13.04 km.

After convergence, with ``sum(max_tasks) >= T`` (which :class:`~mrtpp.core.problem.Problem` requires),
every task has a winner: a robot with a free slot outbids any task without one, as every bid is
positive. A task whose every gain underflows to 0 (costs beyond about 14 500 km at the paper's
discount) cannot be bid on; it is listed in ``info["unassigned_tasks"]`` and the routes are returned as
they are. A run stopped before convergence returns its paths as they are too; tasks in more than one
path are listed in ``info["contested_tasks"]``.
``info["warped_bids"]`` counts the additions in which the cap changed the task added or lowered its
bid.

**Over-limit rule** (``over_limit_discount``, on by default). The released CBBA code applies no distance
limit, while the auction and LRCA discount a bid by 0.1 when the route plus the way back would exceed
``max_distance`` (Algorithm 2). With the setting on, CBBA does the same to the gain of an insertion that
takes the route, back to its depot, past the robot's ``max_distance``, so that the three
auction-type methods bid under one rule; ``over_limit_discount = false`` is the released behaviour.
It uses no randomness; ``seed`` is recorded only.

Kernels are numba (``@njit(cache=True)``), like the proposed auction, so times compare algorithms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from mrtpp.core.outcome import Outcome, StopReason
from mrtpp.core.problem import Problem, Solution
from mrtpp.core.solver import OVER_LIMIT_FACTOR, TaskSolverBase, warm_up_problem
from mrtpp.core.stopping import StoppingRule

NONE = -1  # no winner


@dataclass(frozen=True)
class CBBASettings:
    """Every option of the CBBA adapter.

    Attributes
    ----------
    bid_warping : cap every bid by the robot's bids on the tasks already in its bundle (Johnson et al.,
        2010), so that the rounds converge on any costs; ``False`` is the unwarped rule of Choi et al.
        (2009), which may cycle when the costs break the triangle inequality.
    max_rounds : stop after this many rounds even without convergence (``None``: only the time limit).
    over_limit_discount : the auction's over-limit rule (Algorithm 2): a gain whose insertion takes the
        route, back to the robot's depot, past ``max_distance`` is multiplied by 0.1. ``False`` applies no
        distance limit, as the released CBBA code.
    stop_on_repeat : stop as soon as the state after a round (bundles, paths, winners, winning bids) equals
        the state after an earlier round: the rounds then cycle forever. ``False`` runs on to the limit.
    """

    bid_warping: bool = False
    max_rounds: int | None = None
    over_limit_discount: bool = True
    stop_on_repeat: bool = True


PAPER = CBBASettings()
WARPED = CBBASettings(bid_warping=True)
PROFILES = {"paper": PAPER, "warped": WARPED}


@njit(cache=True)
def _outbids(gain, mine, y_view, z_view):
    """Does a bid ``gain`` by robot ``mine`` beat the winning bid ``y_view`` held by ``z_view``?"""
    if gain > y_view:
        return True
    return gain == y_view and z_view != NONE and mine < z_view


@njit(cache=True)
def _build_bundle(i, capacity, bundle, n_bundle, path, n_path, y, z, held, C_rt, C_t, C_tr, rate, warp, limit_m,
                  over_limit, arrive, suffix, warped):
    """Phase 1 for robot ``i``: add outbidding tasks at their best insertion until full or none is left.

    Returns True when a task was added. ``arrive`` and ``suffix`` are scratch rows of length
    ``capacity + 1``. Gain of inserting ``j`` before path position ``n``: its own reward plus, for the
    tasks after it, their rewards times ``discount ** (detour / unit) - 1``, O(1) per position from the
    suffix sums of the path's rewards. With ``warp`` the bid on ``j`` is ``min(gain, cap)``, ``cap`` =
    the robot's bid on the last task of its bundle (the lowest, as bids never rise along a bundle); the
    task added is the one of highest gain among those whose bid outbids. ``warped[0]`` counts the
    additions in which the cap changed the task added or lowered its bid. A gain whose insertion makes
    the route, back to the depot, longer than ``limit_m`` is multiplied by ``over_limit`` (1: no rule).
    """
    n_tasks = C_t.shape[0]
    added = False
    while n_bundle[i] < capacity:
        cap = y[i, bundle[i, n_bundle[i] - 1]] if warp and n_bundle[i] > 0 else math.inf
        length = n_path[i]
        travelled = 0.0
        for n in range(length):
            task = path[i, n]
            travelled += C_rt[i, task] if n == 0 else C_t[path[i, n - 1], task]
            arrive[n] = travelled
        suffix[length] = 0.0
        for n in range(length - 1, -1, -1):
            suffix[n] = suffix[n + 1] + math.exp(rate * arrive[n])
        closed = travelled + C_tr[path[i, length - 1], i] if length > 0 else 0.0
        best_gain = -1.0
        best_bid = 0.0
        best_task = NONE
        best_at = 0
        free_gain = -1.0
        free_task = NONE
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
                    route_m = closed + new_legs - old_leg
                else:
                    route_m = reach + C_tr[j, i]
                if route_m > limit_m:
                    gain *= over_limit
                if gain > gain_j:
                    gain_j = gain
                    at_j = n
            if gain_j > free_gain and _outbids(gain_j, i, y[i, j], z[i, j]):
                free_gain = gain_j
                free_task = j
            bid_j = min(gain_j, cap)
            if _outbids(bid_j, i, y[i, j], z[i, j]) and gain_j > best_gain:
                best_gain = gain_j
                best_bid = bid_j
                best_task = j
                best_at = at_j
        if best_task != free_task or best_bid < best_gain:
            warped[0] += 1
        if best_task == NONE:
            break
        for n in range(length, best_at, -1):
            path[i, n] = path[i, n - 1]
        path[i, best_at] = best_task
        n_path[i] = length + 1
        bundle[i, n_bundle[i]] = best_task
        n_bundle[i] += 1
        held[i, best_task] = True
        y[i, best_task] = best_bid
        z[i, best_task] = i
        added = True
    return added


@njit(cache=True)
def _receive(i, k, j, y_k, z_k, s_k, y, z, s_i):
    """Table 1 of Choi et al. (2009): receiver ``i`` updates its view of task ``j`` from sender ``k``.

    ``y_k, z_k, s_k`` are what ``k`` sent (its bid view, winner view, time stamps); ``y[i, j]``,
    ``z[i, j]`` and ``s_i`` are the receiver's current state. Update copies ``k``'s view, reset clears it;
    neither changes anything when the two views already agree.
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
            heard_s = sent_s[k]
            own_s = s[i]
            for j in range(n_tasks):
                if sent_z[k, j] != z[i, j] or sent_y[k, j] != y[i, j]:  # agreeing views change nothing
                    _receive(i, k, j, sent_y[k, j], sent_z[k, j], heard_s, y, z, own_s)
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
def cbba_round(now, capacity, bundle, n_bundle, path, n_path, y, z, s, held, C_rt, C_t, C_tr, rate, warp, limit_m,
               over_limit, warped):
    """One synchronous CBBA round (bundle building, consensus, release); True if anything changed.

    ``warp`` turns bid warping on; ``warped[0]`` counts the additions the cap changed; ``limit_m`` (per
    robot) and ``over_limit`` are the over-limit rule of :func:`_build_bundle`.
    """
    n_robots = y.shape[0]
    width = bundle.shape[1] + 1
    arrive = np.empty(width)
    suffix = np.empty(width)
    changed = False
    for i in range(n_robots):
        if _build_bundle(i, capacity[i], bundle, n_bundle, path, n_path, y, z, held, C_rt, C_t, C_tr, rate, warp,
                         limit_m[i], over_limit, arrive, suffix, warped):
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

    def snapshot(self) -> tuple[np.ndarray, ...]:
        """Everything the next round depends on: bundles, paths, winners and winning bids.

        The time stamps are left out: after every round of a fully connected network each of them equals
        the round number, so every comparison between them comes out the same in every round.
        """
        filled = np.arange(self.bundle.shape[1]) < self.n_bundle[:, None]
        return (np.where(filled, self.bundle, NONE), np.where(filled, self.path, NONE), self.z.copy(), self.y.copy())


def _same(a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...]) -> bool:
    return all(np.array_equal(x, y) for x, y in zip(a, b))


class CBBASolver(TaskSolverBase):
    """``cbba`` (paper profile): unwarped bids, full connectivity, until convergence, a repeat or the limit.

    Built as ``CBBASolver(**settings)``, any field of :class:`CBBASettings` replaced.
    """

    name = "cbba"
    profiles = PROFILES
    profile = "paper"

    def warm_up(self) -> None:
        """Compile the numba kernels on the contract's tiny problem."""
        self.solve(warm_up_problem(), stop=StoppingRule(60.0), seed=0)

    def solve(self, problem: Problem, *, stop: StoppingRule, seed: int) -> Solution:
        """Run CBBA rounds until convergence, a repeated state, ``max_rounds`` or the deadline of ``stop``.

        Parameters
        ----------
        problem : the instance (``max_tasks`` is the bundle length; ``max_distance`` the over-limit rule's).
        stop : the failure limit; the rounds stop at its usable share.
        seed : recorded only (CBBA is deterministic).

        Returns
        -------
        Solution
            The paths; ``outcome.stopped_by`` is :attr:`~StopReason.CONVERGED`, :attr:`~StopReason.REPEAT`,
            the deadline's reason or :attr:`~StopReason.ITERATIONS` (``max_rounds``), and
            ``outcome.converged`` is ``False`` after a repeat or the deadline. ``info``: the settings,
            ``rounds``, ``warped_bids``, ``unassigned_tasks`` and ``contested_tasks`` (task ids in no path /
            in several); after a repeat, ``cycle_rounds`` (the period) and ``repeat_round`` (the round it
            was seen in).
        """
        deadline = stop.start()
        state = _State.empty(problem)
        rate = math.log(problem.discount) / problem.distance_unit
        warped = np.zeros(1, np.int64)
        limit_m = np.asarray(problem.max_distance, dtype=np.float64)
        over_limit = OVER_LIMIT_FACTOR if self.settings.over_limit_discount else 1.0
        rounds = 0
        stopped_by = StopReason.CONVERGED
        saved, saved_round, window = state.snapshot(), 0, 1  # Brent's cycle detection: exact, O(1) states kept
        cycle = {}
        while True:
            rounds += 1
            changed = cbba_round(rounds, state.capacity, state.bundle, state.n_bundle, state.path, state.n_path,
                                 state.y, state.z, state.s, state.held, problem.C_rt, problem.C_t, problem.C_tr,
                                 rate, self.settings.bid_warping, limit_m, over_limit, warped)
            if not changed:
                break
            if self.settings.stop_on_repeat:
                current = state.snapshot()
                if _same(current, saved):
                    stopped_by = StopReason.REPEAT
                    cycle = {"cycle_rounds": rounds - saved_round, "repeat_round": rounds}
                    break
                if rounds - saved_round == window:
                    saved, saved_round, window = current, rounds, 2 * window
            if deadline.expired():
                stopped_by = deadline.reason
                break
            if self.settings.max_rounds is not None and rounds >= self.settings.max_rounds:
                stopped_by = StopReason.ITERATIONS
                break
        routes = [state.path[i, : state.n_path[i]].tolist() for i in range(problem.n_robots)]
        visits = state.held.sum(axis=0)
        info = {**self.params, "rounds": rounds, **cycle, "warped_bids": int(warped[0]),
                "unassigned_tasks": np.flatnonzero(visits == 0).tolist(),
                "contested_tasks": np.flatnonzero(visits > 1).tolist(), "seed": seed}
        converged = stopped_by in (StopReason.CONVERGED, StopReason.ITERATIONS)
        return Solution(routes, info, Outcome(stopped_by, converged))


class CBBAWarpedSolver(CBBASolver):
    """``cbba-warped``: the same rounds with bid warping (Johnson et al., 2010), which always converge."""

    name = "cbba-warped"
    profile = "warped"
    roles = ("inflation-probe", "matrix-comparison")
