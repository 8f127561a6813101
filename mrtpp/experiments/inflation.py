"""How much a solve slows down when another solve runs beside it (``mrtpp perf --inflation``).

The same isolated solves (:class:`mrtpp.harness.isolation.IsolatedSolve`, as a benchmark runs them) of the
fixed perf instance are timed alone and beside a busy search, interleaved repetition by repetition so that
whatever else the machine does affects both alike. The solvers timed are those that declare the
``inflation-probe`` role, the busy search the first that declares ``busy-neighbour``
(:data:`mrtpp.core.solver.ROLES`). The ratio of the medians is the inflation a second worker would add to
every stored time; it chose the one-solve-at-a-time default.
"""

from __future__ import annotations

import statistics
import time
from typing import Callable

from mrtpp.harness.isolation import IsolatedSolve
from mrtpp.core.problem import Problem
from mrtpp.core.solver import solvers_with_role
from mrtpp.core.stopping import StoppingRule


def busy_solver() -> str:
    """The busy search: the first registered solver declaring the ``busy-neighbour`` role."""
    return solvers_with_role("busy-neighbour")[0]


def _timed(problem: Problem, solver: str) -> float:
    run = IsolatedSolve(problem, solver, {}, StoppingRule(600.0), 0)
    run.conn.poll(600.0)
    return run.result().solve_time_s


def measure_inflation(problem: Problem, repetitions: int = 5, solvers: tuple[str, ...] | None = None,
                      progress: Callable[[str], None] | None = None) -> dict[str, dict[str, float]]:
    """Median solve time in seconds of each solver alone and beside a busy search (:func:`busy_solver`),
    and their ratio; ``solvers`` default to those declaring the ``inflation-probe`` role."""
    solvers = solvers_with_role("inflation-probe") if solvers is None else solvers
    busy_name = busy_solver()
    times: dict[str, dict[str, list[float]]] = {name: {"alone": [], "beside": []} for name in solvers}
    for repetition in range(repetitions):
        for name in solvers:
            if progress:
                progress(f"{name} repetition {repetition + 1}/{repetitions}")
            times[name]["alone"].append(_timed(problem, name))
            busy = IsolatedSolve(problem, busy_name, {}, StoppingRule(600.0, 30.0), 0)
            time.sleep(1.0)  # past the busy child's warm-up, into its search
            try:
                times[name]["beside"].append(_timed(problem, name))
            finally:
                busy.kill()
    result = {}
    for name, measured in times.items():
        alone, beside = statistics.median(measured["alone"]), statistics.median(measured["beside"])
        result[name] = {"alone_s": alone, "beside_s": beside, "ratio": beside / alone}
    return result


def inflation_lines(result: dict[str, dict[str, float]], repetitions: int = 5) -> list[str]:
    """One line per solver of :func:`measure_inflation`'s ``result`` (of ``repetitions`` repetitions)."""
    return [f"{name}: {1000 * figures['alone_s']:.2f} ms alone, {1000 * figures['beside_s']:.2f} ms beside "
            f"{busy_solver()}: {figures['ratio']:.2f}x (medians of {repetitions}, interleaved)"
            for name, figures in result.items()]
