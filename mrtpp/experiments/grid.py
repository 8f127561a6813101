"""The benchmark runner: instances -> shared cost matrices -> every solver, isolated -> stored rows.

For each instance and trial the group's instance source makes the problem once (a draw from a seed
derived from map, spec and trial, its cost matrices built with the grid's planner and cached; or a file
read as it stands), and the same :class:`Problem` goes to every solver. Each solve runs in its own child
process under a hard limit (:mod:`mrtpp.harness.isolation`).
The paper's scoring of failures (Section V-B): a run past the limit, or one that crashed, counts as the
limit and the penalty distance (30 km). A solution that does not validate is stored as ``infeasible``
with its real distances. Rows are written by this (coordinating) process only, each as its run ends.
"""

from __future__ import annotations

import json
import os
import signal
import time
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

from mrtpp.harness.config import BenchConfig, GridCell, RunKey, SolverEntry, config_to_dict, grid_name
from mrtpp.harness.isolation import SolveOutcome
from mrtpp.store.results import CoordinatorLock, ResultsStore, RunRow
from mrtpp.store.best_known import BestKnown, problem_digest
from mrtpp.store.pictures import store_route_pictures
from mrtpp.core.bounds import lower_bound_m
from mrtpp.sources.costs import build_cost_matrices
from mrtpp.maps import load_map
from mrtpp.core.problem import Problem, Solution, evaluate
from mrtpp.core.provenance import machine, versions
from mrtpp.core.solver import over_budget

@dataclass(frozen=True, kw_only=True)
class Job:
    """One solve of one problem by one solver.

    Attributes
    ----------
    group, instance, trial : where the job sits in its grid (``instance`` the name its source gives it).
    seed : the seed the instance was drawn with (0 for a problem that is not drawn).
    solver_seed : the seed the solver is given (the trial, unless a study varies it on one draw).
    entry, settings, config_hash : the solver, its settings and the run key's settings digest.
    problem, matrix_time_s, lower_bound_m, problem_hash : the problem and what was measured of it.
    instance_label : the name best-known solutions are listed under.
    """

    group: str
    instance: str
    trial: int
    seed: int
    solver_seed: int
    entry: SolverEntry
    settings: dict
    config_hash: str
    problem: Problem
    matrix_time_s: float
    lower_bound_m: float
    problem_hash: str
    instance_label: str

    @property
    def key(self) -> RunKey:
        return RunKey(self.instance, self.trial, self.entry.label, self.config_hash)


def solver_label(entry: SolverEntry, settings: dict) -> str:
    """``label`` with its settings, e.g. ``lkh3-minmax {"budget_s": 10.0}`` (who found a best-known)."""
    return f"{entry.label} {json.dumps(settings, sort_keys=True)}" if settings else entry.label


def pending_jobs(
    config: BenchConfig,
    done: set[tuple],
    *,
    cache_dir: Path | None,
    workers: int,
    on_matrix: Callable[[str, int, int, int], None] | None = None,
    scheduler: str | None = None,
) -> list[Job]:
    """Every job of the grid that is not stored yet, with its problem built (matrices cached), once each.

    Each cell's instance source makes the problem (:meth:`~mrtpp.sources.base.Source.problem`);
    ``on_matrix(instance, trial, done_pairs, total_pairs)`` reports matrix-building progress; with a Dask
    ``scheduler`` address the matrices are built on its workers.
    """
    pmap = load_map(config.map)
    settings = {entry.label: config.solver_settings(entry) for entry in config.solvers}
    draws: dict[tuple[str, str, int], list[GridCell]] = {}
    for cell in config.cells():
        draws.setdefault((cell.group, cell.instance, cell.trial), []).append(cell)
    jobs = []
    done = set(done)  # grows as jobs are queued: an instance listed in two groups is solved once
    for (group, instance, trial), cells in draws.items():
        missing = list({cell.key: cell for cell in cells if cell.key not in done}.values())
        if not missing:
            continue
        done.update(cell.key for cell in missing)
        progress = (lambda d, t, s=instance, k=trial: on_matrix(s, k, d, t)) if on_matrix else None

        def build(drawn, progress=progress):
            return build_cost_matrices(pmap, drawn, config.planner, robot_radius_m=config.robot_radius_m,
                                       workers=workers, cache_dir=cache_dir, progress=progress, scheduler=scheduler)

        made = missing[0].source.problem(instance, trial, config, build)
        bound = lower_bound_m(made.problem, threads=workers)
        digest = problem_digest(made.problem)
        for cell in missing:
            jobs.append(Job(group=group, instance=instance, trial=trial, seed=made.seed, solver_seed=trial,
                            entry=cell.entry, settings=settings[cell.entry.label], config_hash=cell.key.config_hash,
                            problem=made.problem, matrix_time_s=made.matrix_time_s, lower_bound_m=bound,
                            problem_hash=digest, instance_label=made.label))
    return jobs


def make_row(job: Job, outcome: SolveOutcome, config: BenchConfig) -> RunRow:
    """The stored row of a finished job; distances always come from :func:`mrtpp.core.problem.evaluate`.

    An infeasible solution keeps its real distances when it still visits every task exactly once (over
    ``max_tasks`` or ``max_distance``, limits the paper treats as soft); one that leaves tasks out or
    repeats them has no comparable length and is scored with the penalty distance, like a failure.
    A solve whose measured time exceeds the limit is a timeout (the paper's rule), whatever the kill at
    the limit plus grace did; so is an anytime solve that answered past its search budget beyond the
    budget rule (:func:`~mrtpp.core.solver.over_budget`: 2%, at least 0.1 s), and one whose outcome says it did
    not converge (``converged = False``: it stopped early only because it could never finish, e.g. CBBA
    whose rounds repeat). Their routes and measured time are kept for inspection, not scored.
    """
    row: RunRow = {
        "instance": job.instance, "trial": job.trial, "solver": job.entry.label, "config_hash": job.config_hash,
        "grp": job.group, "map": config.map, "planner": config.planner, "seed": job.seed,
        "problem_hash": job.problem_hash,
        "matrix_time_s": job.matrix_time_s, "lower_bound_m": job.lower_bound_m,
        "time_limit_s": config.time_limit_s, "budget_s": config.budget_s,
        "penalty_m": config.penalty_m, "info": outcome.info, "error": outcome.error,
        "versions": versions(), "machine": outcome.machine or machine(),
        "finished_at": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }
    row["concurrent_solves"] = outcome.concurrent_solves
    returned = outcome.status == "returned"
    unconverged = returned and not outcome.ended.converged
    budget_s = config.solve_terms(job.settings)[1].budget_s  # the search budget its stopping rule gave
    late = returned and over_budget(outcome.solve_time_s, budget_s)
    if returned and (outcome.solve_time_s > config.time_limit_s or unconverged or late):
        if unconverged:
            error = f"stopped without converging ({outcome.ended.stopped_by}) after {outcome.solve_time_s:.4g} s"
        elif outcome.solve_time_s > config.time_limit_s:
            error = f"answered after {outcome.solve_time_s:.4g} s, over the {config.time_limit_s:g} s limit"
        else:
            note = outcome.ended.budget_note
            error = (f"answered after {outcome.solve_time_s:.4g} s, over its {budget_s:g} s search budget"
                     + (f" ({note})" if note else ""))
        row.update(status="timeout", solve_time_s=config.time_limit_s, routes=outcome.routes, violations=[],
                   max_distance_m=config.penalty_m, total_distance_m=None, error=error,
                   info={**outcome.info, "measured_solve_time_s": outcome.solve_time_s})
        return row
    if outcome.status == "returned":
        try:
            evaluation = evaluate(job.problem, Solution(outcome.routes, outcome.info))
        except (ValueError, IndexError, TypeError) as err:
            row.update(status="infeasible", solve_time_s=outcome.solve_time_s, routes=outcome.routes,
                       violations=[f"routes cannot be evaluated: {err}"],
                       max_distance_m=config.penalty_m, total_distance_m=None)
            return row
        complete = evaluation.complete
        row.update(status="ok" if evaluation.feasible else "infeasible", solve_time_s=outcome.solve_time_s,
                   routes=outcome.routes, violations=evaluation.violations,
                   max_distance_m=evaluation.max_distance_m if complete else config.penalty_m,
                   total_distance_m=evaluation.total_distance_m if complete else None)
    else:
        row.update(status=outcome.status, solve_time_s=config.time_limit_s, routes=None, violations=[],
                   max_distance_m=config.penalty_m, total_distance_m=None)
    return row


@dataclass
class RunSummary:
    """What one call of :func:`run_grid` did."""

    runs: int
    skipped: int
    failures: int
    wall_time_s: float


def run_grid(
    config: BenchConfig,
    results_dir: str | Path,
    executor,
    *,
    workers: int,
    redo_failed: bool = False,
    redo_shared: bool = False,
    store: ResultsStore | None = None,
    on_matrix: Callable[[str, int, int, int], None] | None = None,
    on_start: Callable[[int], None] | None = None,
    on_row: Callable[[dict], None] | None = None,
) -> RunSummary:
    """Run every job of ``config`` that is not yet in ``<results_dir>/runs.sqlite``.

    ``executor`` is a :class:`mrtpp.harness.executors.LocalExecutor` or ``DaskExecutor``; ``redo_failed``
    runs the stored timeouts and crashes again, replacing their rows, and ``redo_shared`` the stored runs that
    shared the machine with another solve (their times are inflated); ``store`` is the caller's open store,
    opened under its :class:`~mrtpp.store.results.CoordinatorLock` (else this call takes the lock and opens
    the store itself); ``on_start`` gets the number of pending runs, ``on_row`` every stored row as soon as
    it is committed. When every job has run, the paths of the grid's route picture are planned and stored
    if the store has none for its run (:func:`mrtpp.store.pictures.store_route_pictures`).
    """
    if store is None:
        with CoordinatorLock(results_dir), ResultsStore(results_dir) as own:
            return run_grid(config, results_dir, executor, workers=workers, redo_failed=redo_failed,
                            redo_shared=redo_shared, store=own, on_matrix=on_matrix, on_start=on_start, on_row=on_row)
    begin = time.perf_counter()
    results_dir = Path(results_dir)
    done = store.done_keys(redo_failed=redo_failed, redo_shared=redo_shared)
    total = len({cell.key for cell in config.cells()})
    jobs = pending_jobs(config, done, cache_dir=results_dir / "cache", workers=workers, on_matrix=on_matrix,
                        scheduler=getattr(executor, "scheduler", None))
    if on_start:
        on_start(len(jobs))
    failures = 0

    def finished(job: Job, outcome: SolveOutcome) -> None:
        nonlocal failures
        row = make_row(job, outcome, config)
        store.add(row)
        if row["status"] == "ok":
            store.offer_best(BestKnown(job.problem_hash, job.instance_label, row["max_distance_m"], row["routes"],
                                       solver_label(job.entry, job.settings), row["finished_at"]))
        failures += row["status"] != "ok"
        if on_row:
            on_row(row)

    executor.run(jobs, config, finished)
    store_route_pictures(store, [config])
    return RunSummary(len(jobs), total - len(jobs), failures, time.perf_counter() - begin)


@contextmanager
def claimed_grid(config: BenchConfig, defaults: BenchConfig, results_dir: str | Path):
    """Lock and open ``<results_dir>/runs.sqlite`` and claim the grid there: yields ``(name, store)``.

    ``name`` is :func:`mrtpp.harness.config.grid_name` of ``config`` against its scenario ``defaults``, with a
    digest suffix when that name is taken by other settings (:meth:`ResultsStore.claim_grid`).
    """
    with CoordinatorLock(results_dir), ResultsStore(results_dir) as store:
        yield store.claim_grid(grid_name(config, defaults), config_to_dict(config), config.identity()), store


@contextmanager
def termination_as_interrupt():
    """Make SIGTERM stop a run the way Ctrl-C does: the running solve is killed, the store closed cleanly.

    A run started in the background (``nohup``, ``&``) ignores SIGINT, so ``kill PID`` is how it is
    stopped; without this the store would be left with its write-ahead log and the solve's process
    group running on. Forked solver processes inherit the handler and simply exit on SIGTERM.
    """
    coordinator = os.getpid()

    def interrupt(signum, frame):
        if os.getpid() != coordinator:
            os._exit(128 + signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
