"""LKH-3 baseline of Table I (Section V): the problem as one asymmetric distance-constrained VRP.

The released adapter's transform builds ``TYPE : ADCVRP`` over ``2R + T + 1`` nodes: a
virtual depot (node 1), one start node ``s_i`` per robot (entered only from the virtual depot), the
task nodes, and one return node ``e_i`` per robot (task to ``e_i`` costs ``C_tr[j, i]``). ``s_i`` to a
task costs ``C_rt[i, j]``, tasks between themselves ``C_t``, ``s_i`` to ``e_i`` 0 (an idle robot), and
every other arc a large constant. Costs are integer metres; ``VEHICLES = R``, unit demand on tasks.

Own depot (``own_depot``, the min-max profile). The released transform let a route that left from
``s_i`` come back through any ``e_q``. With the offsets it cannot: the arc into ``s_i`` costs
``i M`` and the arc out of ``e_q`` costs ``(R - q) M`` with ``M`` above every route limit, and
``DISTANCE = R M + L``. A route ``s_i -> ... -> e_i`` carries exactly ``R M`` on top of its length, while any other matching of starts to returns has a route with ``q < i``
that carries at least ``(R + 1) M`` and so breaks ``DISTANCE``. The offsets add the same constant to
every solution's total, so the objective is unchanged. Per-robot limits ride on the same arcs: robot
``i``'s start arc carries ``L - l_i`` more (``L`` the largest limit), and its start node demands
``Q - max_tasks[i]`` (``Q = CAPACITY``, the largest capacity), so each robot keeps its own ``l_i`` and
``max_tasks[i]``. The routes are read off the tour by start node; should LKH still return a route through
another robot's return node (it penalises that, it does not forbid it), the route stays with its start
robot, is evaluated back to that robot's own depot, and ``info["wrong_returns"]`` counts it.

* ``lkh3`` (paper profile): the released transform without the own-depot offsets (with them LKH-3
  found no feasible tour at T200R50 in 250 s: the offsets dominate its penalty search), ``DISTANCE``
  from ``1.5 x max_distance``, ``SPECIAL``, ``MAX_TRIALS = 1000``, ``RUNS = 1``; objective total
  distance; bounded by the failure limit. Each route belongs to the robot whose start node opens it and
  is evaluated back to that robot's own depot, whichever return node LKH-3 closed it with (the depots
  lie in one strip, so LKH-3's objective and ours differ little); ``info["wrong_returns"]`` counts them.
  From scratch, as released, LKH-3 sometimes ends on a tour that breaks a constraint, and elkai then
  returns no tour (seen in 6 of the 17 Table I instances of one trial, T200R90 among them); with
  ``greedy_start = true`` (a setting, e.g. in a scenario's ``[[solvers]]`` entry) it started from
  :func:`greedy_tour` and solved T200R90 in 5.4 s (14.49 km) where from scratch it found nothing in 67 s.
* ``lkh3-minmax``: LKH-3 applies ``MTSP_OBJECTIVE = MINMAX`` only to TSP/ATSP problems (an ADCVRP
  solves identically with and without it), and for those its min-max penalty ignores
  ``MTSP_MAX_SIZE`` (checked: capacity 6 gave a 15-task route), so that objective cannot carry
  ``max_tasks``. The min-max profile therefore keeps the ADCVRP and steps the route limit down from
  the best largest route found towards :func:`mrtpp.core.bounds.search_bound_m`, one LKH-3 run per step:

  - the first incumbent is the better of :func:`greedy_tour` (13928 m on T200R20-s1-exact) and the
    balanced construction (see ``balanced_start``), kept until a run beats it (a run at the real 15 km
    limit returned a worse largest route than its own start);
  - each run aims at ``target = best - share x (best - bound)`` and starts from the best tour
    (``INITIAL_TOUR_FILE``); ``share`` starts at 0.5 and halves after every run that finds nothing
    within its target (never below ``tolerance_m``); a failure proves nothing, so no floor rises.
    After 16 runs of 0.5 s (10 s on a quiet machine; LKH's limit is CPU time, so this count does not
    depend on the load) on T200R20-s1-exact, seeds 0, 1, 2: 12195, 12171, 12273 m. Doubling ``share``
    after a success gave 12279, 12179, 12337 m; starting at 0.25 and growing it by 1.5, 12209, 12399,
    12215 m (the bound is 12033 m; the previous bisection: 12307, 12267, 12153 m at 10 s);
  - every run's ``TIME_LIMIT`` is ``run_share`` of the budget, at least ``min_run_s`` (0.5 s of a 10 s
    budget) with its own seed ``seed + 1 + k``: many seeds' worth of short searches rather than one
    long run whose tour is lost if it is still going at the deadline;
  - LKH-3's ``TIME_LIMIT`` is CPU time after reading the problem, so the wall clock decides: each
    run's limit is cut to what the pace of the previous run (wall seconds per limit second: 1.5 at
    load 2, 2 to 8 at load 5 to 12 on this 2-core machine) says fits before the deadline, and a run still
    going then is killed (at load 10, 10 s finished 3 to 5 runs: 12412, 12641, 12515 m). The
    problem is printed once: the graphs of all targets share one scale and differ in their start arcs
    (``scale_m`` of :func:`adcvrp_graph`);
  - ``subgradient = false``: no subgradient ascent (``SUBGRADIENT = NO``). The ascent took 10 s of CPU
    on T500R50-s1-exact (0.6 s on T200R20), so at a 10 s budget no run finished there; without it two did;
  - ``balanced_start = true`` (the default) also builds the ``ortools-minmax`` construction
    :func:`~mrtpp.baselines.tasks.balanced_insertion.balanced_insertion` and the better feasible of the two
    starts is the first incumbent: at a 10 s budget on T200R20-s1-exact, seeds 0, 1, 2, 12059, 12059,
    12079 m (at load 6 to 7, and again at load 2) where the greedy start alone gave 12475, 12409, 12413 m (both at load 6 to 7), and 12231,
    12218, 12326 m at load 2; on T500R50-s1-exact that start is at the lower bound (0.37 s).

  It stops at the search budget (wall time from the start of ``solve``, LKH-3's start-up excluded:
  the child process is started by ``warm_up``) or when the best route is within ``tolerance_m`` of the
  lower bound, and returns the best feasible solution (the greedy tour's routes if none was). Should the
  set-up alone (the bound, the problem text, the two starts) outlast the budget, as at thousands of tasks,
  it returns the best start at once with a one-line ``outcome.budget_note``; the bound is the harness's, computed
  with the problem (:func:`mrtpp.core.bounds.lower_bounds`), when the solve runs under the benchmark harness.

``SEED`` is ``seed + 1`` (LKH reads 0 as "seed from the clock", which is what the released code ran);
the k-th min-max run uses ``seed + 1 + k``.
"""

from __future__ import annotations

import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mrtpp.baselines.tasks import lkh_runner
from mrtpp.baselines.tasks.balanced_insertion import balanced_insertion
from mrtpp.core.bounds import search_bound_m
from mrtpp.core.outcome import Outcome, StopReason
from mrtpp.core.problem import Problem, Solution, evaluate
from mrtpp.core.solver import TaskSolverBase
from mrtpp.core.stopping import Deadline, StoppingRule


@dataclass(frozen=True)
class LKH3Settings:
    """Every option of the LKH-3 adapter (one place; profiles below).

    Attributes
    ----------
    distance_factor : ``DISTANCE`` is this times each robot's ``max_distance`` (1.5 in the paper).
    max_trials, runs : LKH-3 ``MAX_TRIALS`` and ``RUNS`` of each run.
    minmax : step the route limit down towards the lower bound (see the module docstring).
    run_share, min_run_s : each min-max run's ``TIME_LIMIT`` is ``run_share`` of the budget, at least
        ``min_run_s`` seconds (the last run gets what is left).
    tolerance_m : the smallest step of the min-max target below the best largest route, in metres.
    own_depot : enforce returns to the robot's own depot with arc offsets (see the module docstring).
    greedy_start : paper profile: start LKH-3 from :func:`greedy_tour` instead of from scratch (the
        min-max profile always does).
    balanced_start : min-max profile: the first incumbent is the better feasible of :func:`greedy_tour`
        and :func:`~mrtpp.baselines.tasks.balanced_insertion.balanced_insertion` (the ``ortools-minmax`` start);
        ``False``: the greedy tour alone.
    subgradient : run LKH-3's subgradient ascent for its candidate sets (once per min-max search, its
        penalties reused through ``PI_FILE``); ``False`` is ``SUBGRADIENT = NO``.
    """

    distance_factor: float = 1.5
    max_trials: int = 1000
    runs: int = 1
    minmax: bool = False
    run_share: float = 0.05
    min_run_s: float = 0.25
    tolerance_m: float = 1.0
    own_depot: bool = True
    greedy_start: bool = False
    subgradient: bool = True
    balanced_start: bool = True


PAPER = LKH3Settings(own_depot=False)
MINMAX = LKH3Settings(distance_factor=1.0, minmax=True, subgradient=False)
PROFILES = {"paper": PAPER, "minmax": MINMAX}


@dataclass(frozen=True)
class ADCVRPGraph:
    """The transformed graph of the module docstring, ready to print as TSPLIB.

    Attributes
    ----------
    weights : (2V + T + 1, 2V + T + 1) int64 arc costs (``V`` vehicles); node order depot, starts, tasks,
        returns.
    distance : the ``DISTANCE`` limit.
    capacity : the ``CAPACITY``.
    demands : (2V + T + 1,) int64 demands.
    precision : the LKH ``PRECISION`` that keeps ``precision x weight`` within LKH's ``int`` costs.
    vehicles : ``VEHICLES``: the robots, plus an idle one when there is a single robot.
    """

    weights: np.ndarray
    distance: int
    capacity: int
    demands: np.ndarray
    precision: int
    vehicles: int


def route_bound_m(problem: Problem) -> int:
    """An upper bound on the length of any route that respects ``max_tasks`` (integer metres)."""
    legs = int(min(problem.max_tasks.max(), problem.n_tasks))
    return int(math.ceil(problem.C_rt.max() + (legs - 1) * problem.C_t.max() + problem.C_tr.max())) + legs + 1


def adcvrp_graph(problem: Problem, limit_m: np.ndarray, own_depot: bool = True,
                 scale_m: np.ndarray | None = None) -> ADCVRPGraph:
    """Build the ADCVRP transform for per-robot route limits ``limit_m`` (metres, may be inf).

    ``own_depot`` adds the offsets of the module docstring that make a route return to its own robot's
    depot; without them the graph is the released transform (any return node closes any route).
    ``scale_m`` (default ``limit_m``; a limit above it is lowered to it) sets ``L``, ``M`` and
    ``DISTANCE``: graphs of the same scale differ in the start arcs alone (the min-max search relies on
    it to print the problem once and to reuse one set of subgradient penalties).

    A limit is lowered by 0.5 m per leg so that a route within it in rounded metres is within it in
    real metres too; limits above :func:`route_bound_m` are clipped to it. LKH-3 mishandles an ADCVRP
    with one vehicle (it returns no tour), so a single robot gets an idle partner: a vehicle with
    capacity 0 and limit 0 whose start and return nodes are joined only to each other.
    """
    R, T = problem.n_robots, problem.n_tasks
    V = max(R, 2)
    capacity = np.zeros(V, dtype=np.int64)
    capacity[:R] = np.minimum(problem.max_tasks, T)
    limits = _integer_limits(problem, limit_m, V)
    if scale_m is not None:
        limits = np.minimum(limits, _integer_limits(problem, scale_m, V))
    largest = int(limits.max() if scale_m is None else _integer_limits(problem, scale_m, V).max())
    step = largest + 1 if own_depot else 0
    distance = V * step + largest
    forbidden = 2 * distance + 1
    n = 2 * V + T + 1
    starts = 1 + np.arange(V)
    tasks = 1 + V + np.arange(T)
    returns = 1 + V + T + np.arange(V)
    weights = np.full((n, n), forbidden, dtype=np.int64)
    weights[0, starts] = np.arange(V) * step + (largest - limits)
    weights[returns, 0] = (V - np.arange(V)) * step
    weights[np.ix_(starts[:R], tasks)] = np.rint(problem.C_rt)
    weights[np.ix_(tasks, tasks)] = np.rint(problem.C_t)
    weights[np.ix_(tasks, returns[:R])] = np.rint(problem.C_tr)
    weights[starts, returns] = 0
    np.fill_diagonal(weights, 0)
    demands = np.zeros(n, dtype=np.int64)
    demands[tasks] = 1
    demands[starts] = capacity.max() - capacity
    precision = int(max(1, min(100, 10**9 // forbidden)))
    return ADCVRPGraph(weights, distance, int(capacity.max()), demands, precision, V)


def _integer_limits(problem: Problem, limit_m: np.ndarray, vehicles: int) -> np.ndarray:
    """Per-vehicle route limits of :func:`adcvrp_graph` in integer metres (0 for an idle vehicle)."""
    R = problem.n_robots
    slack = 0.5 * (np.minimum(problem.max_tasks, problem.n_tasks) + 1)
    limits = np.zeros(vehicles, dtype=np.int64)
    limits[:R] = np.minimum(np.floor(np.asarray(limit_m, dtype=np.float64) - slack), route_bound_m(problem))
    return np.maximum(limits, 0)


def adcvrp_text(problem: Problem, graph: ADCVRPGraph) -> str:
    """The TSPLIB ``ADCVRP`` text of ``graph``."""
    header = {"CAPACITY": graph.capacity, "DISTANCE": graph.distance, "VEHICLES": graph.vehicles}
    sections = {"DEMAND_SECTION": [f"{k + 1} {d}" for k, d in enumerate(graph.demands.tolist())],
                "DEPOT_SECTION": ["1", "-1"]}
    return lkh_runner.tsplib_problem(problem.name, "ADCVRP", graph.weights, header, sections)


@dataclass(frozen=True)
class TourRoutes:
    """Routes read off an LKH tour of the transform.

    Attributes
    ----------
    routes : robot ``i``'s tasks in visiting order.
    wrong_returns : routes that ended at another robot's return node.
    unattached : tasks reached without passing a start node first (left out of every route).
    tour : the tour itself, kept to warm-start the next run (``INITIAL_TOUR_FILE``).
    """

    routes: list[list[int]]
    wrong_returns: int
    unattached: int
    tour: tuple[int, ...]


def routes_from_tour(tour: list[int], n_robots: int, n_tasks: int, n_vehicles: int | None = None) -> TourRoutes:
    """Split an LKH tour of the transform (1-based ids; 1 and ids above the dimension are depots).

    ``n_vehicles`` is the graph's vehicle count (default ``n_robots``); tasks on the idle vehicle of a
    single-robot graph count as unattached.
    """
    R, T = n_robots, n_tasks
    V = R if n_vehicles is None else n_vehicles
    n = 2 * V + T + 1
    routes: list[list[int]] = [[] for _ in range(R)]
    vehicle = -1
    wrong = unattached = 0
    for node in tour:
        index = node - 1
        if index == 0 or index >= n:
            vehicle = -1
        elif index <= V:
            vehicle = index - 1
        elif index <= V + T:
            if 0 <= vehicle < R:
                routes[vehicle].append(index - 1 - V)
            else:
                unattached += 1
        elif vehicle >= 0 and index - 1 - V - T != vehicle:
            wrong += 1
    return TourRoutes(routes, wrong, unattached, tuple(tour))


def greedy_tour(problem: Problem, vehicles: int) -> tuple[int, ...]:
    """A start tour of the transform: every route at its own depot and within ``max_tasks``.

    Tasks, nearest to their nearest depot first, go to the nearest robot with room; each robot then
    visits its tasks in nearest-neighbour order. Ids as LKH prints them (depot copies above the
    dimension), so the tour can be an ``INITIAL_TOUR_FILE``.
    """
    R, T, V = problem.n_robots, problem.n_tasks, vehicles
    room = np.minimum(problem.max_tasks, T).astype(np.int64)
    members: list[list[int]] = [[] for _ in range(R)]
    for task in np.argsort(problem.C_rt.min(axis=0), kind="stable"):
        robot = next(i for i in np.argsort(problem.C_rt[:, task], kind="stable") if room[i] > 0)
        members[robot].append(int(task))
        room[robot] -= 1
    routes = []
    for v in range(R):
        left, legs, route = list(members[v]), problem.C_rt[v], []
        while left:
            task = min(left, key=lambda j: legs[j])
            left.remove(task)
            route.append(task)
            legs = problem.C_t[task]
        routes.append(route)
    return tour_of_routes(routes, T, V)


def tour_of_routes(routes: list[list[int]], n_tasks: int, vehicles: int) -> tuple[int, ...]:
    """The transform's tour that drives robot ``i`` along ``routes[i]`` (ids as LKH prints them)."""
    T, V = n_tasks, vehicles
    dimension = 2 * V + T + 1
    tour: list[int] = []
    for v in range(V):
        tour += [1 if v == 0 else dimension + v, 2 + v]
        tour += [2 + V + task for task in (routes[v] if v < len(routes) else [])]
        tour.append(2 + V + T + v)
    return tuple(tour)


class LKH3Solver(TaskSolverBase):
    """``lkh3``: the paper's ADCVRP transform solved by LKH-3 (total distance, ``MAX_TRIALS = 1000``).

    Built as ``LKH3Solver(**settings)``, any field of :class:`LKH3Settings` replaced.
    """

    name = "lkh3"
    profiles = PROFILES
    profile = "paper"

    def __init__(self, **settings) -> None:
        super().__init__(**settings)
        self._session: lkh_runner.LKHSession | None = None
        self._backend = lkh_runner.lkh_backend()

    def warm_up(self) -> None:
        """Start the LKH-3 child process (elkai imported), so that no timed solve pays for it."""
        self._lkh().start()

    def _lkh(self) -> lkh_runner.LKHSession:
        if self._session is None:
            self._session = lkh_runner.LKHSession()
        return self._session

    def _params(self, graph: ADCVRPGraph, seed: int, run_s: float, pi_file: Path | None = None) -> dict:
        params = {"SPECIAL": True, "MAX_TRIALS": self.settings.max_trials, "RUNS": self.settings.runs,
                  "SEED": seed + 1, "PRECISION": graph.precision, "TRACE_LEVEL": 0,
                  "TIME_LIMIT": f"{max(run_s, 0.01):.3f}"}
        if not self.settings.subgradient:
            params["SUBGRADIENT"] = "NO"
        elif pi_file is not None:
            params["PI_FILE"] = pi_file
        return params

    def _run(self, problem: Problem, text: str, params: dict, timeout_s: float, vehicles: int,
             initial: tuple[int, ...] | None) -> TourRoutes:
        # A tour names depot copies above DIMENSION (elkai does); one that repeats the depot id cannot seed a run.
        if initial is not None and len(set(initial)) != len(initial):
            initial = None
        job = lkh_runner.LKHJob(problem.name, text, params, initial)
        tour = self._lkh().solve([job], timeout_s=timeout_s)[0]
        return routes_from_tour(tour, problem.n_robots, problem.n_tasks, vehicles)

    def solve(self, problem: Problem, *, stop: StoppingRule, seed: int) -> Solution:
        """Solve the transform with LKH-3 (in a child process) and map the tour back to routes.

        Parameters
        ----------
        problem : the instance; costs are rounded to integer metres.
        stop : the failure limit (LKH's ``TIME_LIMIT`` and the child's kill time follow it) and the search
            budget (the min-max profile's own, :attr:`default_budget_s`, when it gives none).
        seed : LKH ``SEED`` is ``seed + 1``.

        Raises
        ------
        lkh_runner.LKHError : LKH-3 failed, crashed or was killed at the failure limit.
        """
        s = self.settings
        deadline = stop.start(self.default_budget_s)
        info = {"lkh": self._backend, "seed": seed, "lkh_seed": seed + 1, **self.params}
        limit_m = s.distance_factor * problem.max_distance
        if s.minmax:
            with tempfile.TemporaryDirectory(prefix="mrtpp-lkh3-") as keep:
                return self._minmax(problem, limit_m, seed, deadline, info, Path(keep) / "pi.txt")
        graph = adcvrp_graph(problem, limit_m, own_depot=s.own_depot)
        initial = greedy_tour(problem, graph.vehicles) if s.greedy_start else None
        found = self._run(problem, adcvrp_text(problem, graph), self._params(graph, seed, deadline.remaining_s()),
                          deadline.kill_in_s(), graph.vehicles, initial)
        return Solution(found.routes, {**info, "lkh_calls": 1, "wrong_returns": found.wrong_returns,
                                       "unattached_tasks": found.unattached})

    def _minmax(self, problem: Problem, limit_m: np.ndarray, seed: int, deadline: Deadline, info: dict,
                pi_file: Path) -> Solution:
        """The min-max descent of the module docstring, run until the budget ends.

        The problem is printed once, at the robots' own limits; each run changes only its start arcs
        (the ``scale_m`` of :func:`adcvrp_graph`) and reads the first run's subgradient penalties back
        from ``pi_file``, so the ascent runs once. The wall clock, not LKH's own (CPU time after reading
        the problem), ends the search: each run's ``TIME_LIMIT`` is cut to what the pace of the runs so
        far says fits before the deadline, and a run still going at the deadline is killed and lost.
        """
        s = self.settings
        bound = search_bound_m(problem)
        scale = adcvrp_graph(problem, limit_m, own_depot=s.own_depot)
        head, _, rest = adcvrp_text(problem, scale).partition("EDGE_WEIGHT_SECTION\n")
        tail = rest.partition("\n")[2]
        tours = [greedy_tour(problem, scale.vehicles)]
        if s.balanced_start:
            tours.append(tour_of_routes(balanced_insertion(problem), problem.n_tasks, scale.vehicles))
        starts = [routes_from_tour(list(tour), problem.n_robots, problem.n_tasks, scale.vehicles) for tour in tours]
        scored = [(evaluate(problem, Solution(found.routes)), found) for found in starts]
        feasible = [(e.max_distance_m, k) for k, (e, _) in enumerate(scored) if e.feasible]
        greedy = starts[min(feasible)[1]] if feasible else starts[0]
        best, high = (greedy, min(feasible)[0]) if feasible else (None, math.inf)
        start = greedy
        if deadline.expired():  # the set-up alone took the budget (thousands of tasks): say so, keep the start
            note = f"set-up (problem text, starts, bound) took {deadline.elapsed_s():.1f} s of the search time"
            return Solution(greedy.routes, {**info, "lkh_calls": 0, "improving_runs": 0, "feasible_found": False,
                                            "wrong_returns": greedy.wrong_returns,
                                            "unattached_tasks": greedy.unattached},
                            Outcome(deadline.reason, budget_note=note))
        share = 0.5  # of the gap between the best largest route and the lower bound: the next step
        run_s = max(s.min_run_s, s.run_share * (deadline.stop_at - deadline.start))
        pace = 1.0  # wall seconds per second of TIME_LIMIT, as the last run went
        runs = improved = 0
        last_run_stopped = False
        while True:
            if high - bound <= s.tolerance_m:
                stopped_by = StopReason.LOWER_BOUND
                break
            left_s = deadline.remaining_s()
            if left_s <= 0.0:
                stopped_by = deadline.reason
                break
            target = high - max(share * (high - bound), s.tolerance_m) if math.isfinite(high) else math.inf
            graph = adcvrp_graph(problem, np.minimum(limit_m, target), s.own_depot, scale_m=limit_m)
            text = head + "EDGE_WEIGHT_SECTION\n" + " ".join(map(str, graph.weights[0].tolist())) + "\n" + tail
            left_s = deadline.remaining_s()  # printing the weights takes seconds at thousands of tasks
            if left_s <= 0.0:
                stopped_by = deadline.reason
                break
            limit_s = max(0.01, min(run_s, left_s / pace))
            begun = time.perf_counter()
            try:
                found = self._run(problem, text, self._params(graph, seed + runs, limit_s, pi_file),
                                  min(left_s, deadline.kill_in_s()), graph.vehicles, start.tour)
            except lkh_runner.LKHTimeout:
                stopped_by, last_run_stopped = deadline.reason, True
                break
            pace = (time.perf_counter() - begun) / limit_s
            runs += 1
            trial = evaluate(problem, Solution(found.routes))
            if trial.feasible and trial.complete and trial.max_distance_m < high:
                best = start = found
                high = trial.max_distance_m
                improved += 1
            elif math.isfinite(high):
                share *= 0.5
        chosen = best or greedy
        return Solution(chosen.routes, {**info, "lkh_calls": runs, "improving_runs": improved,
                                        "feasible_found": best is not None, "last_run_stopped": last_run_stopped,
                                        "run_limit_s": run_s, "wrong_returns": chosen.wrong_returns,
                                        "unattached_tasks": chosen.unattached}, Outcome(stopped_by))


class LKH3MinMaxSolver(LKH3Solver):
    """``lkh3-minmax``: the same transform with the route limit bisected towards the longest route."""

    name = "lkh3-minmax"
    profile = "minmax"
    anytime = True  # stopped by the search budget of its stopping rule
    roles = ("improver",)
    default_budget_s = 10.0
