"""LKH-3 baseline of Table I (Section V): the problem as one asymmetric distance-constrained VRP.

The transform (reference-behaviour section 5) builds ``TYPE : ADCVRP`` over ``2R + T + 1`` nodes: a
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
  ``max_tasks``. The min-max profile therefore keeps the ADCVRP, starts at the real ``max_distance`` and
  bisects the route limit between :func:`mrtpp.problem.lower_bound_m` and the best largest route found,
  one LKH-3 run per step, each run warm-started from the best tour so far (``INITIAL_TOUR_FILE``; the
  first from :func:`greedy_tour`, without which LKH-3 returned no tour within 10 s at T500R50) and
  reusing the first run's subgradient penalties (``PI_FILE``). A run that finds nothing within its
  target raises the floor; once the bracket is ``tolerance_m`` wide the floor drops back to the lower
  bound (an LKH failure proves nothing). It stops when the budget ``budget_s`` is spent (a run still
  going then is killed and lost) or the best route is within ``tolerance_m`` of the lower bound. If no
  run produced a feasible solution, the last tour found is returned as it is (or no routes at all).

``SEED`` is ``seed + 1`` (LKH reads 0 as "seed from the clock", which is what the released code ran);
the k-th min-max run uses ``seed + 1 + k``.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from baselines.tasks import lkh_runner
from baselines.tasks.limits import Deadline
from mrtpp.problem import Problem, Solution, evaluate, lower_bound_m


@dataclass(frozen=True)
class LKH3Settings:
    """Every option of the LKH-3 adapter (one place; profiles below).

    Attributes
    ----------
    distance_factor : ``DISTANCE`` is this times each robot's ``max_distance`` (1.5 in the paper).
    max_trials, runs : LKH-3 ``MAX_TRIALS`` and ``RUNS`` of each run.
    minmax : bisect the route limit (see the module docstring).
    budget_s : search budget in seconds (``None``: only the failure limit bounds the search).
    first_run_share : share of the budget the first min-max run may use.
    tolerance_m : width at which the min-max bisection treats its bracket as closed.
    own_depot : enforce returns to the robot's own depot with arc offsets (see the module docstring).
    greedy_start : paper profile: start LKH-3 from :func:`greedy_tour` instead of from scratch (the
        min-max profile always does).
    """

    distance_factor: float = 1.5
    max_trials: int = 1000
    runs: int = 1
    minmax: bool = False
    budget_s: float | None = None
    first_run_share: float = 0.3
    tolerance_m: float = 1.0
    own_depot: bool = True
    greedy_start: bool = False


PAPER = LKH3Settings(own_depot=False)
MINMAX = LKH3Settings(distance_factor=1.0, minmax=True, budget_s=10.0)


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


def adcvrp_graph(problem: Problem, limit_m: np.ndarray, own_depot: bool = True) -> ADCVRPGraph:
    """Build the ADCVRP transform for per-robot route limits ``limit_m`` (metres, may be inf).

    ``own_depot`` adds the offsets of the module docstring that make a route return to its own robot's
    depot; without them the graph is the released transform (any return node closes any route).

    A limit is lowered by 0.5 m per leg so that a route within it in rounded metres is within it in
    real metres too; limits above :func:`route_bound_m` are clipped to it. LKH-3 mishandles an ADCVRP
    with one vehicle (it returns no tour), so a single robot gets an idle partner: a vehicle with
    capacity 0 and limit 0 whose start and return nodes are joined only to each other.
    """
    R, T = problem.n_robots, problem.n_tasks
    V = max(R, 2)
    capacity = np.zeros(V, dtype=np.int64)
    capacity[:R] = np.minimum(problem.max_tasks, T)
    limits = np.zeros(V, dtype=np.int64)
    slack = 0.5 * (capacity[:R] + 1)
    bound = route_bound_m(problem)
    limits[:R] = np.minimum(np.floor(np.asarray(limit_m, dtype=np.float64) - slack), bound)
    limits = np.maximum(limits, 0)
    largest = int(limits.max())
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
    dimension = 2 * V + T + 1
    tour: list[int] = []
    for v in range(V):
        tour += [1 if v == 0 else dimension + v, 2 + v]
        if v < R:
            left, legs = list(members[v]), problem.C_rt[v]
            while left:
                task = min(left, key=lambda j: legs[j])
                left.remove(task)
                tour.append(2 + V + task)
                legs = problem.C_t[task]
        tour.append(2 + V + T + v)
    return tuple(tour)


class LKH3Solver:
    """``lkh3``: the paper's ADCVRP transform solved by LKH-3 (total distance, ``MAX_TRIALS = 1000``)."""

    name = "lkh3"
    profile = PAPER

    def __init__(self, **settings) -> None:
        self.settings = replace(self.profile, **settings)
        self.params = asdict(self.settings)

    def _run(self, problem: Problem, limit_m: np.ndarray, seed: int, run_s: float, timeout_s: float,
             start: TourRoutes | None = None, pi_file: Path | None = None, greedy_start: bool = False) -> TourRoutes:
        graph = adcvrp_graph(problem, limit_m, own_depot=self.settings.own_depot)
        params = {"SPECIAL": True, "MAX_TRIALS": self.settings.max_trials, "RUNS": self.settings.runs,
                  "SEED": seed + 1, "PRECISION": graph.precision, "TRACE_LEVEL": 0,
                  "TIME_LIMIT": f"{max(run_s, 0.01):.3f}"}
        if pi_file is not None:
            params["PI_FILE"] = pi_file
        # A tour names depot copies above DIMENSION (elkai does); one that repeats the depot id cannot seed a run.
        initial = start.tour if start is not None and len(set(start.tour)) == len(start.tour) else None
        if initial is None and greedy_start:
            initial = greedy_tour(problem, graph.vehicles)
        job = lkh_runner.LKHJob(problem.name, adcvrp_text(problem, graph), params, initial)
        tour = lkh_runner.solve([job], timeout_s=timeout_s)[0]
        return routes_from_tour(tour, problem.n_robots, problem.n_tasks, graph.vehicles)

    def solve(self, problem: Problem, *, time_limit: float, seed: int) -> Solution:
        """Solve the transform with LKH-3 (in a child process) and map the tour back to routes.

        Parameters
        ----------
        problem : the instance; costs are rounded to integer metres.
        time_limit : failure limit in seconds (LKH's ``TIME_LIMIT`` and the child's kill time follow it).
        seed : LKH ``SEED`` is ``seed + 1``.

        Raises
        ------
        lkh_runner.LKHError : LKH-3 failed, crashed or was killed at the failure limit.
        """
        s = self.settings
        deadline = Deadline.begin(time_limit, s.budget_s)
        info = {"lkh": lkh_runner.lkh_backend(), "seed": seed, "lkh_seed": seed + 1, **self.params}
        limit_m = s.distance_factor * problem.max_distance
        if s.minmax:
            with tempfile.TemporaryDirectory(prefix="mrtpp-lkh3-") as keep:
                return self._minmax(problem, limit_m, seed, deadline, info, Path(keep) / "pi.txt")
        found = self._run(problem, limit_m, seed, deadline.remaining_s(), deadline.kill_in_s(),
                          greedy_start=s.greedy_start)
        return Solution(found.routes, {**info, "lkh_calls": 1, "wrong_returns": found.wrong_returns,
                                       "unattached_tasks": found.unattached})

    def _minmax(self, problem: Problem, limit_m: np.ndarray, seed: int, deadline: Deadline, info: dict,
                pi_file: Path) -> Solution:
        """The min-max search of the module docstring, run until the budget ends.

        The first run's subgradient node penalties go to ``pi_file`` and every later run reads them
        back (the graphs differ only in the start arcs), so the ascent runs once.

        The first run starts from :func:`greedy_tour` with the robots' limits; should it return no
        tour, the next runs have no limit (any tour can seed a run) until one comes back; until a
        solution is feasible, runs have the robots' limits again; from then on the bisection target.
        """
        s = self.settings
        bound = lower_bound_m(problem)
        best: TourRoutes | None = None
        start: TourRoutes | None = None
        high, low = math.inf, bound
        runs = improved = 0
        while True:
            if deadline.expired():
                stopped_by = deadline.reason
                break
            if high - bound <= s.tolerance_m:
                stopped_by = "lower bound reached"
                break
            if start is None or not math.isfinite(high):
                limits = limit_m if start is not None or runs == 0 else np.full(problem.n_robots, math.inf)
                run_s = s.first_run_share * deadline.remaining_s()
            else:
                if high - low <= s.tolerance_m:
                    low = bound
                target = 0.5 * (low + high)
                limits = np.minimum(limit_m, target)
                run_s = deadline.remaining_s() / max(1.0, math.log2((high - low) / s.tolerance_m))
            # LKH times TIME_LIMIT on its own clock from after reading the problem; the kill is wall-clock
            timeout_s = min(deadline.remaining_s() + 0.5 * run_s, deadline.kill_in_s())
            try:
                found = self._run(problem, limits, seed + runs, run_s, timeout_s, start, pi_file, greedy_start=True)
            except lkh_runner.LKHTimeout:
                stopped_by = f"{deadline.reason} (last run stopped)"
                break
            runs += 1
            trial = evaluate(problem, Solution(found.routes))
            if trial.feasible and trial.max_distance_m < high:
                best = start = found
                high = trial.max_distance_m
                improved += 1
            elif math.isfinite(high):
                low = target
            elif found.tour:
                start = found
        chosen = best or start or TourRoutes([[] for _ in range(problem.n_robots)], 0, 0, ())
        return Solution(chosen.routes, {**info, "lkh_calls": runs, "improving_runs": improved,
                                        "feasible_found": best is not None, "stopped_by": stopped_by,
                                        "wrong_returns": chosen.wrong_returns, "unattached_tasks": chosen.unattached})


class LKH3MinMaxSolver(LKH3Solver):
    """``lkh3-minmax``: the same transform with the route limit bisected towards the longest route."""

    name = "lkh3-minmax"
    profile = MINMAX
    anytime = True  # stopped by the grid's search budget (``budget_s``)
