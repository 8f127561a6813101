"""PyVRP baseline (``pyvrp-minmax``): a multi-depot VRP whose largest route a shrinking route limit drives down.

PyVRP (Wouda, Lan and Kool, INFORMS Journal on Computing 2024) is an iterated local search for vehicle routing
that minimises the total distance. This adapter gives it the problem of Section III and makes the search
min-max from outside, by the route limit every robot shares.

**The model** (:func:`vrp_data`). One PyVRP depot per distinct robot depot: robots whose legs (their ``C_rt``
row and ``C_tr`` column) are equal share one, all ``m`` robots of a single-depot instance among them. One
mandatory client per task, prize-free. One vehicle type per robot (``num_available = 1``, robot ``i`` is
vehicle type ``i``), starting and ending at the robot's own depot, with its own ``max_tasks`` as capacity
and its own ``max_distance`` as PyVRP's ``max_distance``. The one distance matrix has the blocks depot to
task ``C_rt``, task to task ``C_t`` and task to depot ``C_tr``, as given (asymmetric, not metric); durations
are 0. Depot to depot is 0: no vehicle drives such an arc (each starts and ends at its own depot and has no
reload depots, and an unused vehicle has no route at all), and 0 keeps the matrix's largest entry, which
the scale rule reads, a real leg.

**Scaling** (:func:`arc_scale`, :func:`load_unit`). PyVRP computes in integers. Lengths are multiplied by
1000 per metre (per unit of length for unit-less instances) and rounded, so no arc is off by more than half
a millimetre, nor a route by more than ``(L + 1) / 2`` mm for ``L`` tasks; a robot's own limit is lowered by
that much, so a route PyVRP accepts is within the real limit too. The scale drops by powers of ten only
when ``T + R`` arcs of the largest cost would pass ``2**44`` (PyVRP's ``MAX_VALUE``; with its largest
penalty, 1e5 per unit, every penalised cost stays within int64); ``info["scale_per_m"]`` records it.
Each task demands ``load_unit`` units of load, the mean scaled task-to-task arc, and robot ``i`` carries
``max_tasks[i]`` times that: PyVRP's penalty per unit of excess load is capped at 1e5, which with a demand
of 1 would price a task over ``max_tasks`` at 100 m of route (at 1000 units per metre). On
``T200R20-s1-exact`` (15 tasks and 15 km per robot) a unit demand left every 1 s and 3 s solve from scratch
over ``max_tasks`` (routes of more than 15 tasks, 76 km in total), and no solve from the balanced start
below improved on it (12200 m); with the load unit the search reached the lower bound, 12032.7 m, in 8 s.

**The min-max loop** (:meth:`PyVRPMinMaxSolver.solve`). The incumbent starts as the routes of
:func:`~mrtpp.baselines.tasks.balanced_insertion.balanced_insertion` (the ``ortools-minmax`` start), when they
are feasible; ``high`` is its largest route. The budget is shared by ``solves`` PyVRP solves; each gets
``MaxRuntime`` of the time left over the solves left (less the previous solve's set-up time, which
``MaxRuntime`` does not see) and the seed ``seed + k``:

- the solve runs with every robot's limit lowered to ``target = (low + high) / 2`` (its own limit where
  that is lower), at most ``high - max(rounding, 1e-4 high)``, warm-started from the incumbent
  (``initial_solution``). The start is built again for every model: a PyVRP solution keeps the
  feasibility it had in the model it was built for, so a start built for a looser limit passes for
  feasible, stays PyVRP's best and comes back unchanged (one improving solve of 10 and +15.2% on
  MTSP-100 with 5 robots, against +0.03% with the start rebuilt);
- its best solution, mapped back to routes (a route's vehicle type is its robot) and recomputed by
  :func:`mrtpp.core.problem.evaluate`, replaces the incumbent when it is feasible and its largest route is
  shorter;
- ``low`` is the highest of three: the lower bound :func:`mrtpp.core.bounds.lower_bound_m`; the last target
  no solve met (a failure proves nothing; the step cap keeps later solves aiming just below ``high``);
  and the least mean route (total over ``R``) of the improving solves. No largest route is under its
  plan's mean route, and a solve under a limit at or above the optimum, minimising the total, ends near
  the least total within that limit, which is at most ``R`` times the optimum. The least mean route
  comes from the loosest limit, where PyVRP's total is nearest that least total; the latest one, from a
  tight limit where every route is near the limit, stood 1.8% above the optimum on eil51 with 3 robots
  (162.4 where 159.57 is known) and held the search there;
- the search stops when the solves are done, at the deadline, or when ``high`` is within the rounding of
  the lower bound (then optimal). ``info["steps"]`` lists each solve's target and the largest route it
  found.

Should the balanced routes break a limit, the first solve runs at the robots' own limits. When no solve
finds a feasible plan the balanced routes are returned (the evaluator reports their violations).

**Measured** on the min-max mTSP instances of the literature (eil51, Carter and Ragsdale's MTSP-100 and
MTSP-150; all robots at the one depot), as the gap of the largest route to the best published one. The
comparisons ran 3 seeds on MTSP-100 with 5 robots and MTSP-150 with 3, 5 and 10, each solve stopped
after a fixed number of iterations (15000 in all, about a 10 s budget) so that they do not depend on
the load of this shared 2-core machine:

- ``low`` with the least mean route: mean gap +0.05%; without the mean route +0.23% (MTSP-150 with
  3 robots: +1.0% and +1.6% on two of the seeds, most solves failing between the bound and the first
  incumbents);
- how the budget is split: 10 solves +0.05%, 20 solves (of half the iterations) +0.23%. With ``low``
  from the latest mean route instead, 10, 20 and 40 solves gave +0.06%, +0.03% and +0.34%, and timed
  10 s runs (seed 0; eil51 with 3 robots, MTSP-100 with 5, MTSP-150 with 5 and 10) +0.30%, +0.06% and
  +0.06% with 5, 10 and 20 solves;
- PyVRP's default parameters (``SolveParams()``) are kept: updating the penalties every 50 solutions
  instead of 500, with their cap at 20 per unit, gave +0.18% against +0.06%.

The twelve instances, one solve at a time at a 10 s budget, seed 0 (largest route / best published /
gap / wall seconds; "bound": stopped at the lower bound, optimal):

    eil51     3   159.57 /   159.57  +0.00%  10.00      MTSP-150   3  13038.34 / 13075.80  -0.29%  10.01
    eil51     5   118.13 /   118.13  +0.00%   9.99      MTSP-150   5   8481.99 /  8477.96  +0.05%  10.00
    eil51    10   112.07 /   112.07  +0.00%   6.01 bound MTSP-150  10   5590.88 /  5590.64  +0.00%  10.00
    MTSP-100  3  8509.16 /  8509.16  +0.00%  10.00      MTSP-150  20   5246.49 /  5246.49  +0.00%   8.02 bound
    MTSP-100  5  6765.73 /  6765.73  +0.00%  10.00      MTSP-150  30   5246.49 /  5246.49  +0.00%   6.03 bound
    MTSP-100 10  6359.12 /  6358.49  +0.01%  10.01
    MTSP-100 20  6359.12 /  6358.49  +0.01%  10.00

Mean gap -0.02%; every run the budget ended was within 5 ms of it. One seed is one draw: an earlier run of
the twelve, with ``low`` from the latest mean route, had +1.79% on eil51 with 3 robots (the rule above)
and +1.46% on MTSP-150 with 10 (the solves after 5590.88 all failed; the fixed-iteration runs above
reached 5557.41 there, under the best published). On ``T200R20-s1-exact`` the 10 s search ends at
12032.8 m, the lower bound being 12032.7 m.

PyVRP's search stops by the clock, so a run repeats exactly per seed only when ``max_iterations`` ends
every solve first.
"""

from __future__ import annotations

import importlib.metadata
import math
import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from mrtpp.baselines.tasks.balanced_insertion import balanced_insertion
from mrtpp.core.bounds import lower_bound_m
from mrtpp.core.errors import InputError
from mrtpp.core.outcome import Outcome, StopReason
from mrtpp.core.problem import Problem, Solution, evaluate
from mrtpp.core.solver import TaskSolverBase, warm_up_problem
from mrtpp.core.stopping import StoppingRule

try:  # the optional extra `pyvrp`; imported with the module, so that no solve's clock pays for it
    import pyvrp
    from pyvrp.exceptions import PenaltyBoundWarning
    from pyvrp.stop import MaxIterations, MaxRuntime, MultipleCriteria
except ImportError:
    pyvrp = None


@dataclass(frozen=True)
class PyVRPSettings:
    """Every option of the PyVRP adapter.

    Attributes
    ----------
    solves : the search budget (wall time from the start of ``solve``, 10 s unless the stopping rule gives
        one) is shared by this many PyVRP solves.
    max_iterations : each solve also stops after this many iterations (``None``: the clock alone); when they
        end every solve before its clock does, the search repeats exactly per seed.
    """

    solves: int = 10
    max_iterations: int | None = None


PROFILES = {"minmax": PyVRPSettings()}

SCALE_PER_M = 1000
"""Integer units per metre (per unit of length): every arc is rounded by at most half a millimetre."""

TOTAL_CAP = 2**44
"""The largest scaled length of a solution (PyVRP's ``MAX_VALUE``): times PyVRP's largest penalty, 1e5 per
unit, every penalised cost stays within int64."""

MIN_STEP = 1e-4
"""The least step of a target below the best largest route, as a share of that route."""


def arc_scale(problem: Problem) -> int:
    """Integer units per metre: :data:`SCALE_PER_M`, or the largest power of ten below it at which ``T + R``
    arcs of the largest cost stay within :data:`TOTAL_CAP`."""
    largest = float(max(problem.C_rt.max(), problem.C_t.max(), problem.C_tr.max()))
    if largest <= 0.0:
        return SCALE_PER_M
    room = TOTAL_CAP / (largest * (problem.n_tasks + problem.n_robots))
    return int(min(SCALE_PER_M, 10 ** max(0, math.floor(math.log10(room)))))


def load_unit(task_arcs: np.ndarray, n_tasks: int) -> int:
    """Each task's demand: the mean scaled task-to-task arc, at least 1 and at most ``TOTAL_CAP / T``."""
    return int(max(1, min(round(float(task_arcs.mean())), TOTAL_CAP // n_tasks)))


@dataclass(frozen=True)
class VRPModel:
    """The PyVRP model of a problem (module docstring).

    Attributes
    ----------
    data : the ``pyvrp.ProblemData``: depots, then one client per task; vehicle type ``i`` is robot ``i``.
    depot_of : (R,) int, each robot's PyVRP depot.
    scale : integer units per metre (:func:`arc_scale`).
    limit_m : (R,) each robot's ``max_distance`` less the rounding of its longest route, in metres.
    rounding_m : the most by which a scaled route can differ from the real one, in metres.
    """

    data: Any
    depot_of: np.ndarray
    scale: int
    limit_m: np.ndarray
    rounding_m: float


def vrp_data(problem: Problem) -> VRPModel:
    """Build the PyVRP model of the module docstring."""
    R, T = problem.n_robots, problem.n_tasks
    legs = np.concatenate([problem.C_rt, problem.C_tr.T], axis=1)
    _, first, inverse = np.unique(legs, axis=0, return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first)] = np.arange(len(first))  # depots numbered by their first robot
    depot_of = rank[inverse.reshape(-1)]
    owners = np.sort(first)
    D = len(owners)
    scale = arc_scale(problem)
    matrix = np.zeros((D + T, D + T), dtype=np.int64)
    matrix[:D, D:] = np.rint(problem.C_rt[owners] * scale)
    matrix[D:, :D] = np.rint(problem.C_tr[:, owners] * scale)
    matrix[D:, D:] = np.rint(problem.C_t * scale)
    np.fill_diagonal(matrix, 0)
    load = load_unit(matrix[D:, D:], T)
    capacity = np.minimum(problem.max_tasks, T)
    rounding_m = 0.5 * (int(capacity.max()) + 1) / scale
    limit_m = problem.max_distance - 0.5 * (capacity + 1) / scale
    locations = [pyvrp.Location(float(x), float(y)) for x, y in problem.robots[owners]]
    locations += [pyvrp.Location(float(x), float(y)) for x, y in problem.tasks]
    depots = [pyvrp.Depot(k) for k in range(D)]
    clients = [pyvrp.Client(D + j, delivery=[load]) for j in range(T)]
    vehicles = [pyvrp.VehicleType(1, capacity=[load * int(capacity[i])], start_depot=int(depot_of[i]),
                                  end_depot=int(depot_of[i]), max_distance=_units(limit_m[i], scale),
                                  name=f"robot {i}")
                for i in range(R)]
    data = pyvrp.ProblemData(locations, clients, depots, vehicles, [matrix], [np.zeros_like(matrix)])
    return VRPModel(data, depot_of, scale, limit_m, rounding_m)


def _units(length_m: float, scale: int) -> int:
    """A route limit in integer units, rounded down (no limit: int64's largest)."""
    if not math.isfinite(length_m):
        return int(np.iinfo(np.int64).max)
    return max(0, int(math.floor(length_m * scale)))


def with_limit(model: VRPModel, target_m: float):
    """The model's ``ProblemData`` with every robot's route limit lowered to ``target_m`` where it is above."""
    data = model.data
    types = [vehicle.replace(max_distance=_units(min(model.limit_m[i], target_m), model.scale))
             for i, vehicle in enumerate(data.vehicle_types())]
    return data.replace(vehicle_types=types)


def pyvrp_solution(data, routes: list[list[int]]):
    """The solution of ``data`` that drives robot ``i`` along ``routes[i]`` (empty routes left out).

    Build it for the model it starts: a PyVRP solution keeps the feasibility it had in the model it was
    built for.
    """
    return pyvrp.Solution(data, [pyvrp.Route(data, route, robot) for robot, route in enumerate(routes) if route])


def routes_of(solution, n_robots: int) -> list[list[int]]:
    """Task ids per robot, read off a PyVRP solution (a route's vehicle type is its robot)."""
    routes: list[list[int]] = [[] for _ in range(n_robots)]
    for route in solution.routes():
        routes[route.vehicle_type()] = [activity.idx for activity in route if activity.is_client()]
    return routes


class PyVRPMinMaxSolver(TaskSolverBase):
    """``pyvrp-minmax``: PyVRP's iterated local search under a route limit bisected towards the lower bound.

    Built as ``PyVRPMinMaxSolver(**settings)``, any field of :class:`PyVRPSettings` replaced.

    Raises
    ------
    InputError
        PyVRP is not installed (the optional extra ``pyvrp``), or ``solves`` is below 1.
    """

    name = "pyvrp-minmax"
    profiles = PROFILES
    profile = "minmax"
    anytime = True  # stopped by the search budget of its stopping rule
    default_budget_s = 10.0

    def __init__(self, **settings) -> None:
        if pyvrp is None:
            raise InputError(f"{self.name} needs PyVRP, which is not installed: pip install -e '.[pyvrp]'")
        super().__init__(**settings)
        if self.settings.solves < 1:
            raise InputError(f"{self.name}: solves must be at least 1, got {self.settings.solves}")
        self._backend = f"pyvrp {importlib.metadata.version('pyvrp')}"

    def warm_up(self) -> None:
        """Compile the bound's and the construction's kernels and load PyVRP's native code on a tiny problem."""
        PyVRPMinMaxSolver(solves=2).solve(warm_up_problem(), stop=StoppingRule(1.0, 0.05), seed=0)

    def solve(self, problem: Problem, *, stop: StoppingRule, seed: int) -> Solution:
        """Run the min-max loop of the module docstring; the best feasible routes by their largest route.

        Parameters
        ----------
        problem : the instance; lengths are scaled to integers (:func:`arc_scale`).
        stop : the failure limit and the search budget; the search stops at the budget (:attr:`default_budget_s`
            when the rule gives none) or at the usable share of the limit.
        seed : the k-th PyVRP solve runs with seed ``seed + k``.
        """
        s = self.settings
        deadline = stop.start(self.default_budget_s)
        bound = lower_bound_m(problem)
        model = vrp_data(problem)
        best = balanced_insertion(problem)
        start = evaluate(problem, Solution(best))
        high = start.max_distance_m if start.feasible else math.inf
        failed = -math.inf  # the last target no solve met
        mean_route = math.inf  # the least mean route (total over R) of an improving solve
        steps: list[list[float | None]] = []  # per solve: its target (None: own limits), the largest route found
        improved = 0
        setup_s = 0.0
        stopped_by = StopReason.ITERATIONS
        for k in range(s.solves):
            if high - bound <= model.rounding_m:
                stopped_by = StopReason.LOWER_BOUND
                break
            run_s = deadline.remaining_s() / (s.solves - k) - setup_s
            if run_s <= 0.0:
                stopped_by = deadline.reason
                break
            target = math.inf
            if math.isfinite(high):
                low = max(bound, failed, mean_route if math.isfinite(mean_route) else bound)
                target = min(0.5 * (low + high), high - max(model.rounding_m, MIN_STEP * high))
            data = with_limit(model, target)
            criterion = MaxRuntime(run_s)
            if s.max_iterations is not None:
                criterion = MultipleCriteria([MaxIterations(s.max_iterations), criterion])
            begun = time.perf_counter()
            with warnings.catch_warnings():  # a target under what the search reaches drives its penalty to the cap
                warnings.simplefilter("ignore", PenaltyBoundWarning)
                result = pyvrp.solve(data, criterion, seed=(seed + k) % 2**32, collect_stats=False, display=False,
                                     initial_solution=pyvrp_solution(data, best))
            setup_s = max(0.0, time.perf_counter() - begun - result.runtime)
            found = routes_of(result.best, problem.n_robots) if result.is_feasible() else None
            trial = evaluate(problem, Solution(found)) if found is not None else None
            feasible = trial is not None and trial.feasible and trial.complete
            steps.append([target if math.isfinite(target) else None, trial.max_distance_m if feasible else None])
            if feasible and trial.max_distance_m < high:
                best, high = found, trial.max_distance_m
                mean_route = min(mean_route, trial.total_distance_m / problem.n_robots)
                improved += 1
            elif math.isfinite(target):
                failed = target
        info = {"backend": self._backend, "seed": seed, "solves_run": len(steps), "improving_solves": improved,
                "lower_bound_m": bound, "scale_per_m": model.scale, "depots": int(model.depot_of.max()) + 1,
                "steps": steps, **self.params}
        return Solution(best, info, Outcome(stopped_by))
