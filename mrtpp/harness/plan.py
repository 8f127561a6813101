"""``mrtpp plan``: one problem, one task solver, timed as a benchmark run is timed, scored by the one evaluator.

The solver is built with the settings the command line gives (checked against what its class declares,
:func:`mrtpp.core.solver.declared`), warmed up untimed, and its ``solve``, under the stopping rule of
``--time-limit`` and ``--budget``, timed by
:func:`mrtpp.harness.isolation.timed_solve`, the function every benchmark child times with (the median of
up to seven calls when one takes under 0.1 s). It runs in the calling process: the command has no store
to protect and no grid to keep going, so a bad setting stays a one-line input error and a solver's
exception its own one-line failure.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from mrtpp.core import registry
from mrtpp.harness.isolation import timed_solve
from mrtpp.core.bounds import lower_bound_m
from mrtpp.core.errors import InputError
from mrtpp.core.problem import Evaluation, Problem, Solution, evaluate, solution_document
from mrtpp.sources.formats import read_instance
from mrtpp.core.solver import declared
from mrtpp.core.stopping import StoppingRule


class SolveFailed(Exception):
    """The solver raised inside ``solve``: the message names the solver, the problem and the exception."""


def plan_settings(cls, solver: str, compat: str | None, budget_s: float | None,
                  time_limit_s: float) -> tuple[dict, StoppingRule]:
    """The settings ``--compat`` gives solver ``solver`` (class ``cls``) and the stopping rule of
    ``--time-limit`` and ``--budget`` (no budget: the solver's own), checked against its contract.

    Raises
    ------
    InputError
        A compat mode other than ``default`` or ``reference``, or one the solver does not declare
        (``compat_modes``); a budget for a solver that is not ``anytime``, or one not in (0, ``time_limit_s``);
        a limit that is not a positive number of seconds.
    """
    settings = {}
    if compat is not None:
        if compat not in ("reference", "default"):
            raise InputError(f"--compat '{compat}': expected 'reference' or 'default'")
        if compat not in declared(cls, "compat_modes"):
            raise InputError(f"solver '{solver}' has no --compat mode")
        settings["compat"] = compat
    if budget_s is not None:
        if not declared(cls, "anytime"):
            raise InputError(f"solver '{solver}' is not an anytime search; --budget applies to the min-max profiles")
        if not 0 < budget_s < time_limit_s:
            raise InputError(f"--budget {budget_s:g}: must be positive and below --time-limit {time_limit_s:g}")
    return settings, StoppingRule(time_limit_s, budget_s)


@dataclass
class Planned:
    """One solved problem: the routes, their time, the lower bound, the evaluation and the solution document."""

    solver: str
    compat: str | None
    problem: Problem
    solution: Solution
    solve_time_s: float
    lower_bound_m: float
    evaluation: Evaluation
    document: dict

    def write(self, path: str | Path) -> Path:
        """The ``mrtpp-solution/1`` document as a file (its folder made if needed)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.document, indent=1))
        return path

    def summary(self) -> str:
        """One line: largest route against the bound, total, solve time, feasibility."""
        evaluation, bound = self.evaluation, self.lower_bound_m
        gap = 100.0 * (evaluation.max_distance_m / bound - 1.0) if bound > 0 else float("nan")
        quality = f"gap {gap:.2f}%" if evaluation.complete else "INCOMPLETE: tasks left out or repeated"
        return (f"{self.solver}{' (' + self.compat + ')' if self.compat else ''} on {self.problem.name}: "
                f"largest route {evaluation.max_distance_m:.2f} m (lower bound {bound:.2f} m, {quality}), "
                f"total {evaluation.total_distance_m:.2f} m, solve {1000 * self.solve_time_s:.2f} ms, "
                f"{'feasible' if evaluation.feasible else 'INFEASIBLE'}")


def plan_problem(problem_file: str | Path, solver: str, *, compat: str | None = None, time_limit_s: float = 600.0,
                 budget_s: float | None = None, seed: int = 0) -> Planned:
    """Read the problem (a file of any registered format, :func:`mrtpp.sources.formats.read_instance`), build
    and warm up the solver, time its solve, evaluate the routes.

    Raises
    ------
    InputError
        An unknown solver (checked first), an unreadable problem, or bad settings (:func:`plan_settings`).
    SolveFailed
        The solver raised inside ``solve``.
    """
    cls = registry.task_solver(solver)
    problem = read_instance(problem_file)
    settings, stop = plan_settings(cls, solver, compat, budget_s, time_limit_s)
    instance = cls(**settings)
    declared(instance, "warm_up")()
    try:
        solve_time_s, solution = timed_solve(instance, problem, stop, seed)
    except Exception as err:  # noqa: BLE001 - a solver failure is reported in one line, not a traceback
        raise SolveFailed(f"solver '{solver}' failed on {problem.name}: {type(err).__name__}: {err}") from err
    bound = lower_bound_m(problem)
    document = solution_document(problem, solution, solver=solver, solve_time_s=solve_time_s, lower_bound_m=bound)
    return Planned(solver, compat, problem, solution, solve_time_s, bound, evaluate(problem, solution), document)
