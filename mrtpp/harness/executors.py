"""Where isolated solves run: local worker processes, or a Dask cluster.

Both take the same jobs and report each finished one back to the coordinating process, which alone
writes the results store; the same grid therefore gives the same rows either way. For timing runs use
at most one solver process per core (the default ``workers`` = CPU cores): more would make solvers
share cores and inflate every measured time.
"""

from __future__ import annotations

import os
import time
from collections import deque
from dataclasses import replace
from multiprocessing.connection import wait
from typing import Callable

from mrtpp.harness.isolation import IsolatedSolve, SolveOutcome, compile_kernels, solve_isolated
from mrtpp.core.errors import InputError
from mrtpp.core.provenance import machine

Done = Callable[[object, SolveOutcome], None]
COMPILE_LIMIT_S = 900.0
"""Longest a solver's first warm-up may take (seconds): a cold numba compile on a busy machine."""
TIMING_WORKERS = 1
"""Solves at a time in a timing grid unless ``--workers`` says otherwise."""


def check_workers(workers: int | None, option: str = "--workers") -> None:
    """``--workers`` (or the processes of another ``option``, ``--matrix-workers``): none given, or at least one."""
    if workers is not None and workers < 1:
        raise InputError(f"{option} {workers}: needs at least one worker")


def make_executor(workers: int | None, scheduler: str | None, timing: bool = True):
    """``(executor, cores, note)``: where the solves run, this machine's cores (the matrix-building processes
    unless ``--matrix-workers`` says otherwise), a warning.

    A timing grid runs one solve at a time by default (:data:`TIMING_WORKERS`): solves beside each other
    share cores and memory bandwidth and their times are inflated (see the README). Asking for more gives
    ``note``, one line saying so (else ``None``). Matrices are built before the solves, on every core by
    default (their time is not a solve). With ``scheduler`` the solves run on that Dask cluster.
    """
    check_workers(workers)
    cores = os.cpu_count() or 1
    if scheduler:
        return DaskExecutor(scheduler), cores, None
    solves = workers or (TIMING_WORKERS if timing else cores)
    note = None
    if timing and solves > 1:
        note = (f"--workers {solves}: {solves} solves at a time share this machine's {cores} cores, so the "
                f"solve times stored will be inflated (each row records how many ran at once)")
    return LocalExecutor(solves), cores, note


class LocalExecutor:
    """Up to ``workers`` solver child processes at a time on this machine, each under its own deadline.

    Every outcome records the most solves that ran at once during it (``concurrent_solves``): with more
    than one, solvers shared the cores and memory bandwidth, and their times are inflated. Before the
    first run, every solver of the jobs is warmed up once (:func:`~mrtpp.harness.isolation.compile_kernels`).
    """

    scheduler = None  # cost matrices are built locally

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise InputError(f"--workers {workers}: needs at least one worker")
        self.workers = workers

    def run(self, jobs, config, done: Done) -> None:
        pending = deque(jobs)
        solvers = {(job.entry.name, repr(sorted(job.settings.items()))): config.solve_terms(job.settings)[0]
                   for job in pending}
        if solvers:
            compile_kernels([(name, settings) for (name, _), settings in solvers.items()],
                            limit_s=COMPILE_LIMIT_S * len(solvers))
        running: dict[object, list] = {}
        try:
            while pending or running:
                while pending and len(running) < self.workers:
                    job = pending.popleft()
                    settings, stop = config.solve_terms(job.settings)
                    run = IsolatedSolve(job.problem, job.entry.name, settings, stop, job.solver_seed, config.grace_s)
                    running[run.conn] = [job, run, 0]
                for slot in running.values():
                    slot[2] = max(slot[2], len(running))
                timeout = max(0.0, min(run.deadline for _, run, _ in running.values()) - time.monotonic())
                ready = wait(list(running), timeout=timeout)
                now = time.monotonic()
                for conn in list(running):
                    job, run, most = running[conn]
                    if conn in ready:
                        del running[conn]
                        done(job, replace(run.result(), concurrent_solves=most))
                    elif now >= run.deadline:
                        del running[conn]
                        done(job, replace(run.kill(), concurrent_solves=most))
        finally:
            for _, run, _ in running.values():
                run.kill()


def solve_on_worker(*args) -> SolveOutcome:
    """:func:`~mrtpp.harness.isolation.solve_isolated` on a Dask worker, with the worker's machine, so its row
    says where it ran."""
    return replace(solve_isolated(*args), machine=machine())


class DaskExecutor:
    """Solves on a Dask cluster (``pip install mrtpp[cluster]``); each worker still isolates every solve.

    The grid's cost matrices are built on the same cluster (:attr:`scheduler`, read by the runner).
    """

    def __init__(self, address: str) -> None:
        self.scheduler = address
        try:
            from distributed import Client
        except ImportError:
            raise InputError("--scheduler needs the optional extra: pip install 'mrtpp[cluster]'") from None
        try:
            self._client = Client(address, timeout="10s")
        except (OSError, TimeoutError) as err:
            raise InputError(f"--scheduler {address}: cannot connect ({err})") from None

    def run(self, jobs, config, done: Done) -> None:
        from distributed import as_completed

        futures = {}
        for job in jobs:
            settings, stop = config.solve_terms(job.settings)
            future = self._client.submit(solve_on_worker, job.problem, job.entry.name, settings, stop,
                                         job.solver_seed, config.grace_s, pure=False)
            futures[future] = job
        try:
            for future in as_completed(futures):
                job = futures[future]
                try:
                    outcome = future.result()
                except Exception as err:  # noqa: BLE001 - a lost worker is a crashed run, not a lost grid
                    outcome = SolveOutcome("crashed", error=f"dask worker failed: {err}")
                done(job, outcome)
        finally:
            for future in futures:
                future.cancel()

    def close(self) -> None:
        self._client.close()
