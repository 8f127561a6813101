"""The task-solver protocol shared by the proposed auction (Section IV-B) and every task baseline."""

from __future__ import annotations

from typing import Protocol

from mrtpp.problem import Problem, Solution

NO_CONVERGENCE = "no convergence"
"""``info["status"]`` of an iterative solver that stopped unconverged (its state repeated, or it reached its
share of the time limit): the benchmark scores the run as a timeout, the paper's rule for a run that does
not finish (:func:`mrtpp.bench.runner.make_row`)."""


class TaskSolver(Protocol):
    """A method that assigns and orders tasks for every robot.

    Solvers are constructed as ``Solver(**settings)``, where ``settings`` holds every option that
    changes the output. ``solve`` returns routes only; distances and feasibility are always recomputed
    by :func:`mrtpp.problem.evaluate`. ``time_limit`` is in seconds; ``seed`` fixes any randomness.
    A solver may also offer ``warm_up()`` (compile its kernels), which the runner calls before timing.
    An anytime search sets the class attribute ``anytime = True`` and takes a ``budget_s`` setting: the
    benchmark grid then passes its search budget, always below the failure limit ``time_limit``.
    A solver that stops without converging says so with ``info["status"] = NO_CONVERGENCE``.
    """

    name: str

    def solve(self, problem: Problem, *, time_limit: float, seed: int) -> Solution: ...
