"""Run one task solver in its own child process under a hard time limit.

The child (forked, in its own process group so that a solver's own helper processes die with it) builds
the solver, calls ``solve`` with the run's :class:`~mrtpp.core.stopping.StoppingRule`, times that call
alone with ``time.perf_counter`` (the median of a few calls when one takes under 0.1 s:
:func:`timed_solve`, which ``mrtpp plan`` times with too) and sends the routes back through a pipe, with
the solver's figures and its typed :class:`~mrtpp.core.outcome.Outcome`.
The parent never trusts anything else from the child: distances and feasibility are computed later by
:func:`mrtpp.core.problem.evaluate`.

Outcomes: ``returned`` (routes came back), ``timeout`` (no answer by the limit plus the grace period: the
process group is killed), ``crashed`` (the child died or raised; the message is kept).
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import signal
import statistics
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass, field
from multiprocessing.connection import Connection

from mrtpp.core import registry
from mrtpp.core.outcome import Outcome
from mrtpp.core.problem import Problem, Solution
from mrtpp.core.solver import declared
from mrtpp.core.stopping import StoppingRule

_FORK = multiprocessing.get_context("fork")
_INTERPRETER_START_S = 30.0  # allowance for a fresh interpreter to import the solver and load its kernels
REPEAT_BELOW_S = 0.1
"""A solve call shorter than this (seconds) is timed again (:func:`solve_once`)."""
REPEAT_CALLS = 7
REPEAT_TOTAL_S = 1.0


@dataclass
class SolveOutcome:
    """What came back from one isolated solve."""

    status: str                     # returned | timeout | crashed
    solve_time_s: float | None = None
    routes: list[list[int]] | None = None
    info: dict = field(default_factory=dict)  # as stored: the solver's figures and its outcome's fields
    error: str | None = None
    concurrent_solves: int | None = None  # most solves running at once on this machine during this one
    machine: dict | None = None  # where it ran, when not on the coordinator's machine (a Dask worker)
    ended: Outcome = Outcome()  # how a returned solve ended, as the solver said


def _timed_solve(instance, problem: Problem, stop: StoppingRule, seed: int):
    begin = time.perf_counter()
    solution = instance.solve(problem, stop=stop, seed=seed)
    return time.perf_counter() - begin, solution, [[int(task) for task in route] for route in solution.routes]


def timed_solve(instance, problem: Problem, stop: StoppingRule, seed: int) -> tuple[float, Solution]:
    """Time ``instance.solve`` (built and warmed up by the caller) as every benchmark run is timed.

    A call shorter than :data:`REPEAT_BELOW_S` is a few milliseconds of numba code whose single timing
    is dominated by the child's cold caches and first-touch page faults (up to 2x, more than the
    differences between such solvers): it is called again, up to :data:`REPEAT_CALLS` calls in all within
    :data:`REPEAT_TOTAL_S`, and the time is the median call (as ``mrtpp perf`` measures). The first call's
    time is kept in ``info["first_call_s"]``; should a repeated call return other routes (the solver is
    not deterministic), the first call alone counts.

    Returns
    -------
    ``(solve_time_s, solution)``: the time, and the first call's routes (as ``int`` lists) with its
    ``info`` (the timing keys added) and its outcome. A solver's exception propagates.
    """
    first_s, solution, routes = _timed_solve(instance, problem, stop, seed)
    info = dict(solution.info)
    if first_s < REPEAT_BELOW_S:
        times_s = [first_s]
        while len(times_s) < REPEAT_CALLS and sum(times_s) < REPEAT_TOTAL_S:
            again_s, _, again = _timed_solve(instance, problem, stop, seed)
            if again != routes:
                times_s = [first_s]
                info["timing"] = "first call only: a repeated call returned other routes"
                break
            times_s.append(again_s)
        info.update(first_call_s=first_s, timed_calls=len(times_s))
        return statistics.median(times_s), Solution(routes, info, solution.outcome)
    return first_s, Solution(routes, info, solution.outcome)


def solve_once(problem: Problem, solver: str, settings: dict, stop: StoppingRule, seed: int) -> SolveOutcome:
    """Build the solver from its ``settings``, warm it up (untimed), time ``solve`` under ``stop``.

    The time is :func:`timed_solve`'s (the median of up to :data:`REPEAT_CALLS` calls when one is short);
    the routes are always the first call's. Any failure, building included, is a ``crashed`` outcome.
    """
    try:
        instance = registry.task_solver(solver)(**settings)
        declared(instance, "warm_up")()
        solve_time_s, solution = timed_solve(instance, problem, stop, seed)
        return SolveOutcome("returned", solve_time_s, solution.routes, solution.recorded_info(),
                            ended=solution.outcome)
    except BaseException as err:  # noqa: BLE001 - every failure of a solver is a recorded crash
        message = f"{type(err).__name__}: {err}".strip()
        return SolveOutcome("crashed", error=message + "\n" + traceback.format_exc(limit=5))


def _warm_child(solvers: list[tuple[str, dict]]) -> None:
    os.setpgid(0, 0)
    for solver, settings in solvers:
        try:
            declared(registry.task_solver(solver)(**settings), "warm_up")()
        except BaseException:  # noqa: BLE001 - a broken solver fails in its own recorded run instead
            pass


def compile_kernels(solvers: list[tuple[str, dict]], limit_s: float) -> None:
    """Warm every solver up once in a throwaway child before any timed run (untimed, outside every limit).

    A solver's first warm-up on a machine compiles its numba kernels into the on-disk cache (a minute for
    ``auction-ls`` on an idle core, several on a busy one); each run's child then only loads them. Without
    this the first run of each solver would spend its failure limit compiling. The child is killed after
    ``limit_s``, with any helper process a warm-up started; what it did not finish, the runs' warm-ups do.
    """
    process = _FORK.Process(target=_warm_child, args=(solvers,))
    process.start()
    process.join(timeout=limit_s)
    try:  # the child, if still busy, and any helper process a warm-up started (an LKH-3 session)
        os.killpg(process.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        process.kill()
    process.join(timeout=5)


def _child(conn: Connection, problem: Problem, solver: str, settings: dict, stop: StoppingRule, seed: int) -> None:
    os.setpgid(0, 0)
    try:
        conn.send(solve_once(problem, solver, settings, stop, seed))
    finally:
        conn.close()


class IsolatedSolve:
    """A started child process solving one problem under ``stop``; poll it through :attr:`conn`.

    The child is killed at the rule's failure limit plus ``grace_s`` seconds.
    """

    def __init__(self, problem: Problem, solver: str, settings: dict, stop: StoppingRule, seed: int,
                 grace_s: float = 5.0) -> None:
        parent_conn, child_conn = _FORK.Pipe(duplex=False)
        self.conn = parent_conn
        self.time_limit_s = stop.limit_s
        self.deadline = time.monotonic() + stop.limit_s + grace_s
        self._process = _FORK.Process(target=_child, args=(child_conn, problem, solver, settings, stop, seed))
        self._process.start()
        child_conn.close()

    def result(self) -> SolveOutcome:
        """Read the answer once :attr:`conn` is ready (data or end of file)."""
        try:
            outcome = self.conn.recv()
        except (EOFError, OSError):
            self._process.join(timeout=5)
            code = self._process.exitcode
            reason = f"signal {-code}" if code is not None and code < 0 else f"exit code {code}"
            return SolveOutcome("crashed", error=f"solver process died ({reason})")
        finally:
            self.conn.close()
        self._reap()
        return outcome

    def kill(self) -> SolveOutcome:
        """Kill the child's whole process group: the run is a timeout."""
        self._reap(force=True)
        self.conn.close()
        return SolveOutcome("timeout", error=f"no answer within {self.time_limit_s:g} s plus grace")

    def _reap(self, force: bool = False) -> None:
        if force or self._process.is_alive():
            try:
                os.killpg(self._process.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            if self._process.is_alive():
                self._process.kill()
        self._process.join(timeout=5)


def solve_isolated(problem: Problem, solver: str, settings: dict, stop: StoppingRule, seed: int,
                   grace_s: float = 5.0) -> SolveOutcome:
    """Blocking form (used by Dask workers): start, wait up to the limit plus grace, collect or kill.

    A daemonic process (a Dask worker) may not fork multiprocessing children, so there the child is a
    fresh interpreter (``python -m mrtpp.harness.child``) fed the job through its standard input; it
    imports the solver and loads its compiled kernels before the timed call, like the forked child.
    """
    if not multiprocessing.current_process().daemon:
        run = IsolatedSolve(problem, solver, settings, stop, seed, grace_s)
        if run.conn.poll(max(0.0, run.deadline - time.monotonic())):
            return run.result()
        return run.kill()
    time_limit_s = stop.limit_s
    job = pickle.dumps((problem, solver, settings, stop, seed, registry.solvers.table()))
    child = subprocess.Popen([sys.executable, "-m", "mrtpp.harness.child"], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    try:
        answer, errors = child.communicate(job, timeout=time_limit_s + grace_s + _INTERPRETER_START_S)
    except subprocess.TimeoutExpired:
        os.killpg(child.pid, signal.SIGKILL)
        child.communicate()
        return SolveOutcome("timeout", error=f"no answer within {time_limit_s:g} s plus grace")
    if child.returncode != 0 or not answer:
        tail = errors.decode(errors="replace").strip().splitlines()[-1:] or [f"exit code {child.returncode}"]
        return SolveOutcome("crashed", error=f"solver process died ({tail[0]})")
    return pickle.loads(answer)
