"""``auction-hgs``: a hybrid genetic search for the min-max problem, started from ``auction-ls``.

A population of solutions evolves by crossing their giant tours, cutting each child optimally back into
routes and improving it with the local search of ``auction-ls``: the scheme of Vidal's hybrid genetic
search (HGS; Vidal, Crainic, Gendreau, Lahrichi and Rei, Operations Research 60, 2012), which
Mahmoudinazlou and Kwon (Computers & Operations Research 162, 2024) carried over to the min-max
multiple TSP. Solutions are compared as ``auction-ls`` compares them: feasible first, then the route
lengths sorted from the longest down, lexicographically; every length is summed leg by leg on the real
matrices, as :func:`mrtpp.core.problem.evaluate` sums it.

- **Start.** The ``auction-ls`` routes for the same seed (its default rounds) are the best so far and,
  when feasible, the first member, so the result is never worse than them.
- **Giant tour.** A member's routes end to end, in the order of the polar angle of each route's task
  barycentre around the centre of all points (an empty route at its depot's angle), as HGS orders
  CVRP routes; that order of the robots is the member's robot order.
- **Split** (:func:`_split`). For a giant tour and a robot order, the ``k``-th consecutive segment
  (possibly empty) goes to the ``k``-th robot, within its ``max_tasks`` and ``max_distance``. A dynamic
  programme over robots and positions finds the least largest route ``z`` exactly, a second one the
  least total among the cuts within ``z``; ``O(R T L)`` for ``L = min(max_tasks, T)``. When the robots
  are interchangeable (one depot, the same limits: the literature's case) the order does not matter
  and the split is the best cut of the tour over every assignment of segments to robots. With own
  depots it is optimal for the given order only, and the order is a heuristic: the split tries the
  robots in the order the tour reaches the task of least round trip from each depot, and each
  parent's order, and keeps the least ``z``. Should no cut keep ``max_distance``, the cut without it
  is educated; the local search never makes a route that breaks a limit worse but need not repair it,
  and a child still infeasible is dropped (``info["infeasible_offspring"]``).
- **Crossover.** OX: a random cyclic stretch of the first parent's giant tour stays in place, the
  other tasks follow in the second parent's order. Parents are drawn by binary tournaments on the
  biased fitness.
- **Education.** :func:`mrtpp.methods.local_search.search_routes` with no perturbation round: or-opt and 2-opt in
  every route, then the granular min-max moves between routes, on every route (``start_focus = 0``).
  Measured with 30 offspring on the twelve instances below (seed 0): leaving routes under 97% of the
  largest alone (``auction-ls``'s first search) is five times faster on T500R50 but gave a mean gap of
  +1.72% against +1.21%. Three and ten ruin-and-recreate rounds per child (1 s on mtsp51-m5,
  mtsp100-m5 and mtsp150-m3/m5/m10, seeds 0 to 2) gave +1.26% and +1.21%, against +1.12% without.
  Granularity: 8, 12 and 16 neighbours gave +1.01%, +0.85% and +1.18% there, within the spread of
  seeds; ``auction-ls``'s 16 are kept.
- **Population** (as HGS). Survivor selection from ``mu + lambda`` members down to ``mu``: a clone
  (broken-pairs distance 0) first, else the worst biased fitness, rank in the sorted lengths plus
  ``1 - n_elite / n`` times rank in diversity, the mean broken-pairs distance to the ``n_close``
  nearest members. The broken-pairs distance reads depots by class (robots with the same legs share
  one), so on one depot the same routes on other robots are the same member. A population that makes
  ``restart_after`` offspring without a new best starts afresh (the best is kept aside).
- **Population size.** HGS's ``mu = 25, lambda = 40`` lose at short budgets (1 s on mtsp100-m3/m5,
  mtsp150-m3/m5/m10 and mtsp51-m3, seeds 3 to 5: +1.18%, against +0.61% with 10 and 20 and +0.54% with
  5 and 15) and hold their own at 10 s (mtsp51-m5, mtsp100-m5 and mtsp150-m3/m5/m10, seeds 0 to 2:
  -0.12% against -0.03% with 10 and 20, within the spread of seeds). So ``mu`` is sized to the
  offspring the search expects, one member per ``GENERATIONS_PER_MEMBER``, within ``MIN_POPULATION``
  and ``MAX_POPULATION``, and ``lambda = mu + EXTRA_OFFSPRING``; within a budget the offspring are
  estimated from the education time of the first ``CALIBRATION`` members, which, educated from
  scratch, cost about twice a child. With the sizing the same 1 s runs gave +0.39%.
- **First members.** Randomised nearest-neighbour giant tours on ``C_t`` (each next task drawn among
  the ``NEAREST_CHOICES`` nearest unvisited), split and educated.
- **Bound.** The search ends as soon as the best reaches :func:`mrtpp.core.bounds.search_bound_m`
  (stopped by :attr:`~mrtpp.core.outcome.StopReason.LOWER_BOUND`): on five of the literature's
  instances and on every Table I draw tried, where ``auction-ls`` already ends at the farthest task's
  round trip (T500R50: 0.1 s, where 30 offspring take about 0.7 s).

Stopping: by default after ``DEFAULT_GENERATIONS`` offspring, so a seed gives the same routes on any
machine; a search budget (the stopping rule's) alone searches until that budget is spent (the start
included; anytime, not repeatable), and with both the first reached stops. The usable share of the
failure limit (:class:`mrtpp.core.stopping.StoppingRule`) caps every search. The clock is read before
each education, and the search stops when the mean education time would carry it past the deadline;
an education is not interrupted, so the budget can be missed by about one education (on the
literature's sizes a few milliseconds).

Measured on the twelve min-max mTSP instances of :mod:`mrtpp.sources.formats.literature` (2-core shared
machine, load 4 to 5.8, seeds 0 to 2), as the gap of the largest route to the best published one:
default +1.30% (at most +4.20%, mtsp150-m3) in 5 to 150 ms (on the 150-task instances four to nine
times an ``auction-ls`` default solve); 1 s +0.27% (at most +2.13%, mtsp150-m5); 10 s +0.05% (at most
+0.87%, mtsp150-m10). mtsp150-m3, -m5 and -m10 end below the published values on some seeds (lengths
recomputed from the coordinates). mtsp51-m10, mtsp100-m10 and -m20 and mtsp150-m20 and -m30 end at
the bound in milliseconds.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numba import njit

from mrtpp.core.bounds import search_bound_m
from mrtpp.core.errors import InputError
from mrtpp.methods.local_search import DEFAULT_ITERATIONS as START_ROUNDS
from mrtpp.methods.local_search import (
    FOCUS,
    NEAR_DEPOTS,
    NOISE,
    AuctionLSSolver,
    exact_route_length,
    joined_matrix,
    neighbour_lists,
    search_routes,
)
from mrtpp.core.outcome import Outcome, StopReason
from mrtpp.core.problem import Problem, Solution
from mrtpp.core.solver import TaskSolverBase, warm_up_problem
from mrtpp.core.stopping import StoppingRule

DEFAULT_GENERATIONS = 30
"""Offspring of a solve without a budget: 0.1 to 0.2 s on the 150-task literature instances (module docstring)."""

NEIGHBOURS = 16  # nearest tasks of each task that the education's moves between routes try
MIN_POPULATION, MAX_POPULATION = 3, 25  # bounds of the population sized to the expected generations
GENERATIONS_PER_MEMBER = 40  # expected generations per member of a sized population
EXTRA_OFFSPRING = 15  # offspring between two survivor selections, beyond the population's size
CALIBRATION = 3  # first members, timed to estimate the generations a budget allows
NEAREST_CHOICES = 3  # a first member's next task is drawn among this many nearest unvisited ones
CLONE = 1e-12  # broken-pairs distance at or below which two members are clones
UNLIMITED = 2**62


@njit(cache=True)
def _split(giant, order, D, max_tasks, max_distance, n_tasks, limited, routes, n_route):
    """Cut ``giant`` into consecutive routes, the ``k``-th (possibly empty) for robot ``order[k]``.

    A segment for robot ``r`` holds at most ``max_tasks[r]`` tasks and, when ``limited``, is at most
    ``max_distance[r]`` long. The first dynamic programme (over robots in ``order`` and positions in
    ``giant``) finds the least largest route ``z`` over every such cut, the second the least total among
    the cuts whose routes are all within ``z``: both exact for the given ``order``. Fills ``routes`` /
    ``n_route`` and returns ``z`` (``inf`` when no cut keeps the limits, routes untouched). A segment's
    length is summed leg by leg in the evaluator's order, so the limits hold on the real matrices.
    ``O(R T L)`` for ``L`` the largest ``max_tasks`` (at most ``T``); a segment is not extended past
    the largest route of the best cut found with fewer robots, nor past its limit.
    """
    size = len(giant)
    n_robots = len(order)
    largest = np.full((n_robots + 1, size + 1), np.inf)
    largest[0, 0] = 0.0
    upper = np.inf
    for k in range(1, n_robots + 1):
        robot = order[k - 1]
        depot = n_tasks + robot
        limit = max_distance[robot] if limited else np.inf
        cap = min(max_tasks[robot], size)
        largest[k] = largest[k - 1]
        for i in range(size):
            base = largest[k - 1, i]
            if base >= upper:
                continue
            running = D[depot, giant[i]]
            for j in range(i, min(size, i + cap)):
                if j > i:
                    running += D[giant[j - 1], giant[j]]
                if running > limit or running >= upper:
                    break
                cost = running + D[giant[j], depot]
                if cost <= limit and max(base, cost) < largest[k, j + 1]:
                    largest[k, j + 1] = max(base, cost)
        upper = min(upper, largest[k, size])
    z = largest[n_robots, size]
    if z == np.inf:
        return z
    total = np.full((n_robots + 1, size + 1), np.inf)
    start = np.zeros((n_robots + 1, size + 1), dtype=np.int64)
    total[0, 0] = 0.0
    for k in range(1, n_robots + 1):
        robot = order[k - 1]
        depot = n_tasks + robot
        limit = min(max_distance[robot], z) if limited else z
        cap = min(max_tasks[robot], size)
        for j in range(size + 1):
            total[k, j] = total[k - 1, j]
            start[k, j] = j
        for i in range(size):
            base = total[k - 1, i]
            if base == np.inf:
                continue
            running = D[depot, giant[i]]
            for j in range(i, min(size, i + cap)):
                if j > i:
                    running += D[giant[j - 1], giant[j]]
                if running > limit:
                    break
                cost = running + D[giant[j], depot]
                if cost <= limit and base + cost < total[k, j + 1]:
                    total[k, j + 1] = base + cost
                    start[k, j + 1] = i
    j = size
    for k in range(n_robots, 0, -1):
        robot = order[k - 1]
        i = start[k, j]
        n_route[robot] = j - i
        routes[robot, :j - i] = giant[i:j]
        j = i
    return z


@njit(cache=True)
def _order_crossover(first, second, begin, end, child, used):
    """OX: ``first[begin..end]`` (cyclic) kept in place, then the other tasks in ``second``'s order from ``end + 1``."""
    size = len(first)
    used[:] = False
    m = begin
    while True:
        child[m] = first[m]
        used[first[m]] = True
        if m == end:
            break
        m = (m + 1) % size
    at = (end + 1) % size
    for t in range(size):
        task = second[(end + 1 + t) % size]
        if not used[task]:
            child[at] = task
            at = (at + 1) % size


@njit(cache=True)
def _nearest_neighbour_tour(D, first, choices, seed, tour):
    """A giant tour from task ``first``: each next task drawn among the ``choices`` nearest unvisited (``D``)."""
    np.random.seed(seed)
    n_tasks = len(tour)
    visited = np.zeros(n_tasks, dtype=np.bool_)
    near = np.empty(choices, dtype=np.int64)
    gap = np.empty(choices)
    here = first
    tour[0] = here
    visited[here] = True
    for m in range(1, n_tasks):
        found = 0
        for task in range(n_tasks):
            if visited[task]:
                continue
            cost = D[here, task]
            if found < choices:
                found += 1
            elif cost >= gap[found - 1]:
                continue
            pos = found - 1
            while pos > 0 and gap[pos - 1] > cost:
                gap[pos] = gap[pos - 1]
                near[pos] = near[pos - 1]
                pos -= 1
            gap[pos] = cost
            near[pos] = task
        here = near[np.random.randint(found)]
        tour[m] = here
        visited[here] = True


@njit(cache=True)
def _lengths(routes, n_route, D, n_tasks, out):
    """Every robot's route length into ``out``, summed as :func:`mrtpp.core.problem.evaluate` does (metres)."""
    for robot in range(len(n_route)):
        out[robot] = exact_route_length(n_tasks + robot, routes[robot], n_route[robot], D)


@njit(cache=True)
def _neighbours_in_routes(routes, n_route, depot_class, n_tasks, succ, pred):
    """Each task's successor and predecessor in its route; a depot is ``n_tasks`` plus its class."""
    for robot in range(len(n_route)):
        n = n_route[robot]
        depot = n_tasks + depot_class[robot]
        for m in range(n):
            task = routes[robot, m]
            pred[task] = routes[robot, m - 1] if m > 0 else depot
            succ[task] = routes[robot, m + 1] if m + 1 < n else depot


@njit(cache=True)
def _broken_pairs(succ, pred, one, n_others, out):
    """Broken-pairs distance of member ``one`` to members ``0 .. n_others - 1`` (a share of the tasks).

    A task counts once when its successor in ``one`` is next to it (on either side) in no route of the
    other, and once more when it opens a route in ``one`` and is next to no depot of that class there.
    """
    n_tasks = succ.shape[1]
    for other in range(n_others):
        broken = 0
        for task in range(n_tasks):
            after = succ[one, task]
            if after != succ[other, task] and after != pred[other, task]:
                broken += 1
            before = pred[one, task]
            if before >= n_tasks and before != pred[other, task] and before != succ[other, task]:
                broken += 1
        out[other] = broken / n_tasks


@njit(cache=True)
def _giant_tour(routes, n_route, task_xy, centre, depot_angle, giant, order):
    """Routes end to end into ``giant``, robots into ``order`` by the polar angle of their route's barycentre.

    The angle is around ``centre``; a robot without tasks takes its depot's angle, ``depot_angle``.
    Ties keep the lower robot first.
    """
    angle = depot_angle.copy()
    for robot in range(len(n_route)):
        n = n_route[robot]
        if n:
            x = y = 0.0
            for m in range(n):
                x += task_xy[routes[robot, m], 0]
                y += task_xy[routes[robot, m], 1]
            angle[robot] = math.atan2(y / n - centre[1], x / n - centre[0])
    order[:] = np.argsort(angle, kind="mergesort")
    at = 0
    for robot in order:
        giant[at:at + n_route[robot]] = routes[robot, :n_route[robot]]
        at += n_route[robot]


@njit(cache=True)
def _lexicographic_below(a, b):
    """Row ``a`` below row ``b`` lexicographically (two members' lengths, each sorted from the longest down)."""
    for i in range(len(a)):
        if a[i] != b[i]:
            return a[i] < b[i]
    return False


@njit(cache=True)
def _biased_fitness(ranked, dist, n, close, elite, fitness):
    """Vidal's biased fitness of members ``0 .. n - 1`` into ``fitness`` (lower is better); the member to drop.

    ``ranked[i]`` is member ``i``'s route lengths sorted from the longest down, ``dist`` the broken-pairs
    distances. Fitness is the rank in ``ranked`` (lexicographic; ties: lower index first) plus
    ``1 - elite / n`` times the rank in diversity, the mean distance to the ``close`` nearest members
    (the more, the better), both ranks divided by ``n - 1``. The member to drop is the worst clone
    (distance at most ``CLONE`` to another), else the worst.
    """
    if n == 1:
        fitness[0] = 0.0
        return 0
    close = min(close, n - 1)
    contribution = np.empty(n)
    nearest = np.empty(close)
    clone = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        size = 0
        for j in range(n):
            if j == i:
                continue
            d = dist[i, j]
            clone[i] |= d <= CLONE
            if size == close and d >= nearest[close - 1]:
                continue
            if size < close:
                size += 1
            pos = size - 1
            while pos > 0 and nearest[pos - 1] > d:
                nearest[pos] = nearest[pos - 1]
                pos -= 1
            nearest[pos] = d
        contribution[i] = nearest[:close].mean()
    weight = 1.0 - min(elite, n) / n
    for i in range(n):
        cost_rank = diversity_rank = 0
        for j in range(n):
            if j == i:
                continue
            if _lexicographic_below(ranked[j], ranked[i]) or (j < i and not _lexicographic_below(ranked[i], ranked[j])):
                cost_rank += 1
            if contribution[j] > contribution[i] or (contribution[j] == contribution[i] and j < i):
                diversity_rank += 1
        fitness[i] = (cost_rank + weight * diversity_rank) / (n - 1)
    worst = -1
    for i in range(n):
        if worst < 0 or (clone[i] and not clone[worst]) or (clone[i] == clone[worst] and fitness[i] > fitness[worst]):
            worst = i
    return worst


@dataclass(frozen=True)
class AuctionHGSSettings:
    """Every option of ``auction-hgs``.

    Attributes
    ----------
    generations : offspring to make; ``None`` means ``DEFAULT_GENERATIONS`` without a search budget (the
        generations alone stop it) and no limit with one (the budget includes the start).
    population : members kept by a survivor selection (``mu``); ``None`` sizes it to the generations
        the search expects to make (module docstring).
    offspring : members added between two selections (``lambda``); ``None``: the population plus
        ``EXTRA_OFFSPRING``.
    elite : ``n_elite`` of the biased fitness: the diversity rank weighs ``1 - elite / n`` in a population
        of ``n``, which lets about this many of the best survive on their lengths alone.
    close : nearest members a diversity contribution averages over (``n_close``).
    restart_after : offspring without a new best before the population starts afresh.
    neighbours : nearest tasks each task's moves between routes try (the education's granularity).
    """

    generations: int | None = None
    population: int | None = None
    offspring: int | None = None
    elite: int = 4
    close: int = 5
    restart_after: int = 2000
    neighbours: int = NEIGHBOURS


class AuctionHGSSolver(TaskSolverBase):
    """``auction-hgs``: a hybrid genetic search from the ``auction-ls`` routes (module docstring).

    Built as ``AuctionHGSSolver(**settings)``, any field of :class:`AuctionHGSSettings` replaced. The same
    seed gives the same routes whenever the generations (or the bound), not the clock, end the search.
    """

    name = "auction-hgs"
    anytime = True  # a search budget extends the search; the default stops after its generations
    profiles = {"default": AuctionHGSSettings()}

    def __init__(self, **settings) -> None:
        super().__init__(**settings)
        s = self.settings
        for item in ("population", "offspring", "elite", "close", "restart_after", "neighbours"):
            value = getattr(s, item)
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
                raise InputError(f"{self.name}: {item}: expected a positive integer, got {value!r}")
        if s.generations is not None and (isinstance(s.generations, bool) or not isinstance(s.generations, int)
                                          or s.generations < 0):
            raise InputError(f"{self.name}: generations: expected a non-negative integer, got {s.generations!r}")

    def solve(self, problem: Problem, *, stop: StoppingRule = StoppingRule(), seed: int = 0) -> Solution:
        """``auction-ls``, then the genetic search; routes only (evaluate them with
        :func:`mrtpp.core.problem.evaluate`).

        The search ends after its generations, at the bound, or at ``stop``'s deadline (its budget, the start
        included, else the usable share of its limit); ``outcome.stopped_by`` says which.
        """
        deadline = stop.start()
        s = self.settings
        if s.generations is not None:
            generations = s.generations
        else:
            generations = DEFAULT_GENERATIONS if deadline.budget_s is None else UNLIMITED
        start = AuctionLSSolver(iterations=START_ROUNDS).solve(problem, stop=stop, seed=seed)
        search = _Search(problem, s, seed, deadline.stop_at)
        search.seed_with(start.routes)
        start_m = float(search.best.lengths.max())
        done = search.run(generations, timed=s.generations is None and deadline.budget_s is not None)
        best = search.best
        if search.optimal:
            stopped_by = StopReason.LOWER_BOUND
        else:
            stopped_by = deadline.reason if search.timed_out else StopReason.ITERATIONS
        info = {"start": "auction-ls", "start_largest_m": start_m, "generations": done,
                "population": search.mu, "offspring": search.lam, "restarts": search.restarts,
                "infeasible_offspring": search.infeasible, "best_improvements": search.improvements,
                "search_bound_m": search.bound_m, "seed": seed}
        return Solution([best.routes[r, :best.n_route[r]].tolist() for r in range(problem.n_robots)], info,
                        Outcome(stopped_by))

    def warm_up(self) -> None:
        """Load or compile the kernels of the start and of the search."""
        AuctionLSSolver().warm_up()
        AuctionHGSSolver(generations=3, population=2).solve(warm_up_problem())


class _Member:
    """One individual: its routes and their lengths, and the giant tour and robot order they read as."""

    __slots__ = ("routes", "n_route", "lengths", "feasible", "key", "giant", "order")

    def __init__(self, routes, n_route, lengths, feasible, giant, order):
        self.routes, self.n_route, self.lengths, self.feasible = routes, n_route, lengths, feasible
        self.key = tuple(np.sort(lengths)[::-1].tolist())  # compared lexicographically, longest first
        self.giant, self.order = giant, order


class _Search:
    """One solve's genetic search: the matrices, the population and its distances, the best found."""

    def __init__(self, problem: Problem, settings: AuctionHGSSettings, seed: int, stop_at_s: float):
        self.problem, self.s, self.stop_at_s = problem, settings, stop_at_s
        self.rng = np.random.default_rng(seed)
        self.n_tasks, self.n_robots = problem.n_tasks, problem.n_robots
        self.D = joined_matrix(problem)
        self.near_task, self.near_depot = neighbour_lists(
            problem.C_t + problem.C_t.T, problem.C_rt.T + problem.C_tr,
            min(settings.neighbours, problem.n_tasks - 1), min(NEAR_DEPOTS, problem.n_robots))
        self.capacity = int(min(problem.max_tasks.max(), problem.n_tasks))
        self.depot_class = _depot_classes(problem)
        self.interchangeable = bool(np.all(self.depot_class == 0) and np.all(problem.max_tasks == problem.max_tasks[0])
                                    and np.all(problem.max_distance == problem.max_distance[0]))
        self.nearest_task = np.argmin(problem.C_rt + problem.C_tr.T, axis=1)
        self.centre = np.vstack([problem.tasks, problem.robots]).mean(axis=0)
        self.depot_angle = np.arctan2(problem.robots[:, 1] - self.centre[1], problem.robots[:, 0] - self.centre[0])
        self.bound_m = search_bound_m(problem)
        self.mu = settings.population or MAX_POPULATION
        self.lam = settings.offspring or self.mu + EXTRA_OFFSPRING
        self.members: list[_Member] = []
        self.best: _Member | None = None
        self.optimal = self.timed_out = False
        self.restarts = self.infeasible = self.improvements = self.educations = 0
        self.education_s = 0.0
        self.used = np.zeros(self.n_tasks, dtype=np.bool_)
        slots = self.mu + (settings.offspring or self.mu + EXTRA_OFFSPRING) + 1
        self.succ = np.zeros((slots, self.n_tasks), dtype=np.int64)
        self.pred = np.zeros((slots, self.n_tasks), dtype=np.int64)
        self.dist = np.zeros((slots, slots))
        self.ranked = np.zeros((slots, self.n_robots))

    # members ----------------------------------------------------------------------------------------------
    def _member(self, routes, n_route):
        lengths = np.zeros(self.n_robots)
        _lengths(routes, n_route, self.D, self.n_tasks, lengths)
        feasible = bool(np.all(lengths <= self.problem.max_distance)
                        and np.all(n_route <= self.problem.max_tasks))
        giant = np.empty(int(n_route.sum()), dtype=np.int64)
        order = np.empty(self.n_robots, dtype=np.int64)
        _giant_tour(routes, n_route, self.problem.tasks, self.centre, self.depot_angle, giant, order)
        return _Member(routes, n_route, lengths, feasible, giant, order)

    def _tour_order(self, giant):
        """Robots in the order ``giant`` reaches the task of least round trip from each one's depot."""
        position = np.empty(self.n_tasks, dtype=np.int64)
        position[giant] = np.arange(self.n_tasks)
        return np.argsort(position[self.nearest_task], kind="stable").astype(np.int64)

    def _educated(self, giant, inherited=()):
        """The best split of ``giant`` over the candidate robot orders, improved by the local search."""
        orders = [self._tour_order(giant)]
        if not self.interchangeable:
            orders += list(inherited)
        best = None
        for limited in (True, False):
            for order in orders:
                routes = np.zeros((self.n_robots, self.capacity), dtype=np.int64)
                n_route = np.zeros(self.n_robots, dtype=np.int64)
                z = _split(giant, order, self.D, self.problem.max_tasks, self.problem.max_distance, self.n_tasks,
                           limited, routes, n_route)
                if best is None or z < best[0]:
                    best = (z, routes, n_route)
            if best[0] < math.inf:
                break
        routes, n_route = best[1], best[2]
        search_routes(routes, n_route, self.D, self.near_task, self.near_depot, self.problem.max_tasks,
                self.problem.max_distance, 0, self.stop_at_s, int(self.rng.integers(2**32)), 0.0, FOCUS, NOISE)
        return self._member(routes, n_route)

    def seed_with(self, route_lists):
        """Make ``route_lists`` (the start) the best so far and, when feasible, a member."""
        routes = np.zeros((self.n_robots, max(self.capacity, max(map(len, route_lists)))), dtype=np.int64)
        n_route = np.array([len(route) for route in route_lists], dtype=np.int64)
        for robot, route in enumerate(route_lists):
            routes[robot, :len(route)] = route
        self._offer(self._member(routes, n_route))

    def _offer(self, member):
        """Keep ``member`` as the best if it is (feasible first, then the sorted lengths); add it if feasible.

        True when it is the new best.
        """
        best = self.best
        better = best is None or (member.feasible and not best.feasible) or \
            (member.feasible == best.feasible and member.key < best.key)
        if better:
            self.improvements += best is not None
            self.best = member
            self.optimal = member.feasible and member.lengths.max() <= self.bound_m
        if member.feasible:
            self._add(member)
        elif best is not None:
            self.infeasible += 1
        return better

    # population -------------------------------------------------------------------------------------------
    def _add(self, member):
        slot = len(self.members)
        self.members.append(member)
        _neighbours_in_routes(member.routes, member.n_route, self.depot_class, self.n_tasks, self.succ[slot],
                              self.pred[slot])
        row = np.zeros(slot)
        _broken_pairs(self.succ, self.pred, slot, slot, row)
        self.dist[slot, :slot] = row
        self.dist[:slot, slot] = row
        self.dist[slot, slot] = 0.0
        self.ranked[slot] = member.key

    def _remove(self, slot):
        last = len(self.members) - 1
        self.members[slot] = self.members[last]
        self.succ[slot], self.pred[slot], self.ranked[slot] = self.succ[last], self.pred[last], self.ranked[last]
        self.dist[slot, :], self.dist[:, slot] = self.dist[last, :], self.dist[:, last]
        self.dist[slot, slot] = 0.0
        self.members.pop()

    def _fitness(self):
        """The members' biased fitness (:func:`_biased_fitness`) and the member a selection drops."""
        n = len(self.members)
        fitness = np.empty(n)
        worst = _biased_fitness(self.ranked, self.dist, n, self.s.close, self.s.elite, fitness)
        return fitness, worst

    def _select_survivors(self):
        """Down to ``mu`` members: a clone first, else the worst biased fitness, one at a time."""
        while len(self.members) > self.mu:
            self._remove(self._fitness()[1])

    def _tournament(self, fitness):
        a, b = self.rng.integers(len(self.members), size=2)
        return self.members[a if fitness[a] <= fitness[b] else b]

    # the loop ---------------------------------------------------------------------------------------------
    def _stopped(self):
        """The bound is reached, or the next education would likely end past the deadline."""
        if not self.timed_out and time.perf_counter() + self.education_s >= self.stop_at_s:
            self.timed_out = True
        return self.timed_out or self.optimal

    def _timed_offer(self, giant, inherited=()):
        """Educate ``giant`` and offer it (:meth:`_offer`), keeping the mean education time up to date."""
        begin_s = time.perf_counter()
        better = self._offer(self._educated(giant, inherited))
        self.educations += 1
        self.education_s += (time.perf_counter() - begin_s - self.education_s) / self.educations
        return better

    def _fresh_member(self):
        """A member from a randomised nearest-neighbour giant tour; True when it is the new best."""
        tour = np.empty(self.n_tasks, dtype=np.int64)
        _nearest_neighbour_tour(self.problem.C_t, int(self.rng.integers(self.n_tasks)), NEAREST_CHOICES,
                                int(self.rng.integers(2**32)), tour)
        return self._timed_offer(tour)

    def _first_members(self, count):
        """Up to ``count`` fresh members, fewer if the search stops."""
        for _ in range(count):
            if self._stopped():
                return
            self._fresh_member()

    def _size_population(self, generations, timed):
        """``mu`` and ``lambda``: as set, or ``mu`` from the offspring expected (within a budget: at the
        mean education time of the first members)."""
        self._first_members(CALIBRATION)
        if self.s.population is None:
            expected = generations
            if timed:
                expected = (self.stop_at_s - time.perf_counter()) / max(self.education_s, 1e-9)
            self.mu = int(np.clip(round(expected / GENERATIONS_PER_MEMBER), MIN_POPULATION, MAX_POPULATION))
        self.lam = self.s.offspring or self.mu + EXTRA_OFFSPRING

    def run(self, generations, timed):
        """Up to ``generations`` offspring (``timed``: the budget, not a count, is meant to stop the search).

        Returns the offspring made; an offspring is a fresh member while fewer than two members are
        feasible.
        """
        self._size_population(generations, timed)
        self._first_members(self.mu - len(self.members))
        done = since_best = 0
        child = np.empty(self.n_tasks, dtype=np.int64)
        while done < generations and not self._stopped():
            done += 1
            if len(self.members) < 2:
                better = self._fresh_member()
            else:
                fitness = self._fitness()[0]
                first, second = self._tournament(fitness), self._tournament(fitness)
                begin, end = self.rng.integers(self.n_tasks, size=2)
                _order_crossover(first.giant, second.giant, int(begin), int(end), child, self.used)
                better = self._timed_offer(child.copy(), (first.order, second.order))
            since_best = 0 if better else since_best + 1
            if len(self.members) >= self.mu + self.lam:
                self._select_survivors()
            if since_best >= self.s.restart_after:
                self.members.clear()
                self.restarts += 1
                since_best = 0
                self._first_members(self.mu)
        return done


def _depot_classes(problem: Problem) -> np.ndarray:
    """Robots with equal legs to and from every task share a depot class, numbered in order of first robot."""
    classes = np.zeros(problem.n_robots, dtype=np.int64)
    seen: dict[bytes, int] = {}
    for robot in range(problem.n_robots):
        key = problem.C_rt[robot].tobytes() + problem.C_tr[:, robot].tobytes()
        classes[robot] = seen.setdefault(key, len(seen))
    return classes
