"""An example task solver for mrtpp: hardest-first insertion, then moves off the longest route.

docs/own-solver.md walks through this file. Run it beside the built-in solvers without touching the
package (from the checkout)::

    MRTPP_SOLVERS="mine=my_solver:InsertionSolver" PYTHONPATH=examples mrtpp bench T10R2 --solvers mine,auction

The method, on the min-max problem of :class:`mrtpp.core.problem.Problem` (each robot starts and ends at its
own depot, at most ``max_tasks[i]`` tasks and ``max_distance[i]`` metres per robot):

1. **Insertion.** While tasks are left, find for every one its cheapest insertion: the robot and the
   place in its route that give the shortest resulting route, among the robots with room left and
   within their ``max_distance``. Insert the task whose cheapest insertion is the longest (the
   hardest task first, so the far tasks are not left for the end). Once no robot can take any of the
   tasks left within its ``max_distance``, each goes where its route ends least long, over the limit;
   the evaluator then reports the solution infeasible (never hidden).
2. **Improvement**, within the search budget of the stopping rule (1 s when it gives none): move one
   task off the longest route to the place in another route that lowers the longer of the two routes
   most, keeping every limit; stop when no move lowers the longest route, or at the budget.

It is deterministic: ``seed`` is not used. Lengths are in metres, times in seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mrtpp.core.outcome import Outcome, StopReason
from mrtpp.core.problem import Problem, Solution
from mrtpp.core.solver import TaskSolverBase, warm_up_problem
from mrtpp.core.stopping import Deadline, StoppingRule


@dataclass(frozen=True)
class InsertionSettings:
    """Everything that changes the routes of :class:`InsertionSolver` (each field is a setting).

    Attributes
    ----------
    improve : run the improvement phase (``False``: the insertion routes alone).
    """

    improve: bool = True


def route_length_m(problem: Problem, robot: int, route: list[int]) -> float:
    """Depot, the tasks in order, back to the robot's own depot (0 for an empty route), as the evaluator counts."""
    if not route:
        return 0.0
    inner = sum(problem.C_t[a, b] for a, b in zip(route[:-1], route[1:]))
    return float(problem.C_rt[robot, route[0]] + inner + problem.C_tr[route[-1], robot])


def insertion_deltas_m(problem: Problem, robot: int, route: list[int]) -> np.ndarray:
    """(len(route) + 1, T): the length every task adds to ``robot``'s route when inserted at each place.

    Place ``p`` puts the task before ``route[p]`` (``p = len(route)``: last, before the way home).
    """
    into = np.vstack([problem.C_rt[robot]] + [problem.C_t[task] for task in route])  # from the place's predecessor
    out = np.vstack([problem.C_t[:, task] for task in route] + [problem.C_tr[:, robot]])  # to its successor
    stops = [None, *route, None]
    direct = np.array([_leg_m(problem, robot, a, b) for a, b in zip(stops[:-1], stops[1:])])
    return into + out - direct[:, None]


def _leg_m(problem: Problem, robot: int, a: int | None, b: int | None) -> float:
    """The leg from stop ``a`` to stop ``b`` of ``robot``'s route, ``None`` being its depot (0 depot to depot)."""
    if a is None and b is None:
        return 0.0
    if a is None:
        return float(problem.C_rt[robot, b])
    if b is None:
        return float(problem.C_tr[a, robot])
    return float(problem.C_t[a, b])


class InsertionSolver(TaskSolverBase):
    """Hardest-first insertion, then moves off the longest route within the search budget (module docstring)."""

    name = "insertion"
    anytime = True  # spends the search budget of its stopping rule; a grid gives its own
    default_budget_s = 1.0  # the improvement's budget when the rule gives none
    profiles = {"default": InsertionSettings()}

    def warm_up(self) -> None:
        """Run once on the contract's tiny problem, so first-call costs are paid before the clock starts."""
        self.solve(warm_up_problem(), stop=StoppingRule(10.0), seed=0)

    def solve(self, problem: Problem, *, stop: StoppingRule, seed: int) -> Solution:
        """Routes for every robot; not converged when the failure limit ends the insertion."""
        deadline = stop.start(self.default_budget_s)
        routes: list[list[int]] = [[] for _ in range(problem.n_robots)]
        lengths = np.zeros(problem.n_robots)
        over_limit = self._insert_all(problem, routes, lengths, deadline)
        if over_limit is None:
            placed = sum(len(route) for route in routes)
            return Solution(routes, {"placed": placed, **self.params},
                            Outcome(StopReason.TIME_LIMIT, converged=False))
        moves, outcome = 0, Outcome()  # the insertion alone has no search to stop
        if self.settings.improve:
            moves, stopped_by = self._improve(problem, routes, lengths, deadline)
            outcome = Outcome(stopped_by)
        return Solution(routes, {"inserted_over_limit": over_limit, "moves": moves, "budget_s": deadline.budget_s,
                                 **self.params}, outcome)

    def _insert_all(self, problem: Problem, routes, lengths, deadline: Deadline) -> int | None:
        """Insert every task (step 1); the number placed over ``max_distance``, or ``None`` at the time limit."""
        R, T = problem.n_robots, problem.n_tasks
        within = np.full((R, T), np.inf)  # shortest resulting route of robot i with task j, within its limits
        anywhere = np.full((R, T), np.inf)  # the same ignoring max_distance (robots with room only)
        place = np.zeros((R, T), dtype=np.int64)
        place_over = np.zeros((R, T), dtype=np.int64)
        for robot in range(R):
            self._options(problem, robot, routes, lengths, within, anywhere, place, place_over)
        free = np.ones(T, dtype=bool)
        over_limit = 0
        for _ in range(T):
            if deadline.past_limit():  # the usable share of the failure limit, whatever the budget
                return None
            options = np.where(free, within.min(axis=0), -np.inf)
            if np.isfinite(options).any():  # the hardest task some robot can still take within its limits
                task = int(np.argmax(np.where(np.isfinite(options), options, -np.inf)))
                robot = int(np.argmin(within[:, task]))
                position = int(place[robot, task])
            else:  # no robot can take a free task within max_distance: the least overrun, reported
                task = int(np.argmax(np.where(free, anywhere.min(axis=0), -np.inf)))
                robot = int(np.argmin(anywhere[:, task]))
                position = int(place_over[robot, task])
                over_limit += 1
            routes[robot].insert(position, task)
            lengths[robot] = route_length_m(problem, robot, routes[robot])
            free[task] = False
            within[:, task] = anywhere[:, task] = np.inf
            self._options(problem, robot, routes, lengths, within, anywhere, place, place_over, free)
        return over_limit

    @staticmethod
    def _options(problem, robot, routes, lengths, within, anywhere, place, place_over, free=None) -> None:
        """Refresh ``robot``'s row of the insertion options (after its route changed)."""
        within[robot] = anywhere[robot] = np.inf
        if len(routes[robot]) >= problem.max_tasks[robot]:
            return
        resulting = lengths[robot] + insertion_deltas_m(problem, robot, routes[robot])
        allowed = np.where(resulting <= problem.max_distance[robot], resulting, np.inf)
        columns = slice(None) if free is None else free
        anywhere[robot, columns] = resulting.min(axis=0)[columns]
        place_over[robot] = resulting.argmin(axis=0)
        within[robot, columns] = allowed.min(axis=0)[columns]
        place[robot] = allowed.argmin(axis=0)

    @staticmethod
    def _improve(problem: Problem, routes, lengths, deadline: Deadline) -> tuple[int, StopReason]:
        """Move tasks off the longest route (step 2): ``(moves made, why it stopped)``."""
        moves = 0
        while True:
            if deadline.expired():  # the budget, or the usable share of the limit if that comes first
                return moves, deadline.reason
            longest = int(np.argmax(lengths))
            best = (lengths[longest], None)
            for position, task in enumerate(routes[longest]):
                rest = routes[longest][:position] + routes[longest][position + 1:]
                shortened = route_length_m(problem, longest, rest)
                for other in range(problem.n_robots):
                    if other == longest or len(routes[other]) >= problem.max_tasks[other]:
                        continue
                    resulting = lengths[other] + insertion_deltas_m(problem, other, routes[other])[:, task]
                    spot = int(np.argmin(resulting))
                    if resulting[spot] > problem.max_distance[other]:
                        continue
                    worse = max(shortened, resulting[spot])
                    if worse < best[0] - 1e-9:
                        best = (worse, (position, task, other, spot))
            if best[1] is None:
                return moves, StopReason.CONVERGED
            position, task, other, spot = best[1]
            del routes[longest][position]
            routes[other].insert(spot, task)
            lengths[longest] = route_length_m(problem, longest, routes[longest])
            lengths[other] = route_length_m(problem, other, routes[other])
            moves += 1
