"""The scaling study: how far each method goes past the paper's sizes, and what it costs.

For every size of ``mrtpp/scenarios/scaling.toml`` (T100R10 to T10000R1000 on the large map, one draw each):

* the cost matrices are built once with each of :data:`MATRIX_PLANNERS` (past :data:`OVS_MAX_TASKS` tasks
  with the exact planner only, on whose matrices every solver then solves), each build in a fresh
  (spawned) process that does nothing else, so its peak resident memory is the builder's; the build
  time is :attr:`mrtpp.sources.costs.CostMatrices.build_time_s` (the planner's construction excluded, as in
  every benchmark row), the wall time includes it;
* every solver solves the OVS problem through the benchmark harness (:func:`~mrtpp.experiments.grid.pending_jobs`,
  :class:`~mrtpp.harness.executors.LocalExecutor`, one isolated child under the failure limit,
  :func:`~mrtpp.experiments.grid.make_row`), one solve at a time; each solve is wrapped in one more
  process whose only child is the solver's, so that child's peak memory can be read back;
* a solver whose run at one size is not ``ok`` (timed out, crashed or infeasible) is not run at the
  larger sizes: those are recorded as ``skipped``, naming the run that stopped it;
* the OVS-vs-exact comparison: a solver that declares the ``matrix-comparison`` role
  (:data:`mrtpp.core.solver.ROLES`) also solves the problem built on the exact matrices, and both plans
  are evaluated on the exact lengths, the true travel distance.
  :func:`compare_on_table1` does the same on the Table I trial-0 draws.

* peak resident memory per stage: the matrix build's process, the coordinator while it builds the
  problem and its lower bound (its peak started afresh), each solver's process.

Every record goes to the results store as soon as it exists (:class:`mrtpp.store.records.StudyRecords`);
a rerun skips what is recorded with the same settings, so the study can be stopped and resumed.
"""

from __future__ import annotations

import multiprocessing
import resource
import time
from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np

from mrtpp.core import registry
from mrtpp.harness.config import BenchConfig, Group, SolverEntry, load_config, with_overrides
from mrtpp.harness.executors import LocalExecutor
from mrtpp.harness.isolation import SolveOutcome
from mrtpp.store.records import StudyRecords
from mrtpp.experiments.grid import Job, make_row, pending_jobs
from mrtpp.core.provenance import machine, versions
from mrtpp.sources.costs import build_cost_matrices
from mrtpp.maps import load_map
from mrtpp.core.problem import Problem, Solution, evaluate
from mrtpp.core.solver import declared, solvers_with_role
from mrtpp.sources.scenario import derive_seed, draw_instance, parse_spec

MATRIX_PLANNERS = ("ovs", "exact")
"""Every size's matrices are built and timed with both: the paper's planner and the optimum."""
OVS_MAX_TASKS = 5000
"""Past this many tasks only the exact matrices are built, and every solver solves on them: OVS took 1121 s
on two processes at T5000R500 and would take about 75 min at T10000R1000 (the exact builder: seconds)."""
COMPARE_ROLE = "matrix-comparison"
"""The role of the solvers run on both matrices (:func:`mrtpp.core.solver.solvers_with_role`)."""

Note = Callable[[str], None]

_SOLVE_KEY = ("study", "instance", "solver", "matrices", "budget_s", "seed", "config_hash")
RECORD_KEYS = {"provenance": ("study",), "matrix": ("instance", "planner"), "problem": ("instance",),
               "solve": _SOLVE_KEY, "skipped": _SOLVE_KEY}
"""The fields that identify each kind of record the study stores (:attr:`mrtpp.core.study.Study.record_keys`)."""


def scaling_config(time_limit_s: float | None = None, budget_s: float | None = None,
                   path: str | Path = "scaling") -> BenchConfig:
    """``mrtpp/scenarios/scaling.toml`` (or ``path``) with any override."""
    config, _ = with_overrides(load_config(path), time_limit_s=time_limit_s, budget_s=budget_s)
    return config


def _status_mb(field: str) -> float:
    """``VmRSS`` (resident now) or ``VmHWM`` (its peak) of this process in MiB, from ``/proc/self/status``.

    ``VmHWM`` starts afresh with the process image, unlike ``ru_maxrss``, which a spawned child inherits
    from the parent it was forked from before its ``exec``.
    """
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith(f"{field}:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def _peak_mb(who: int) -> float:
    return resource.getrusage(who).ru_maxrss / 1024  # kilobytes on Linux


def _build_child(conn, map_spec: str, instance, planner: str, robot_radius_m: float, workers: int,
                 cache_dir: str, scheduler: str | None) -> None:
    import tracemalloc

    pmap = load_map(map_spec)
    baseline_mb = _status_mb("VmRSS")
    tracemalloc.start()
    begin = time.perf_counter()
    matrices = build_cost_matrices(pmap, instance, planner, robot_radius_m=robot_radius_m, workers=workers,
                                   cache_dir=Path(cache_dir), scheduler=scheduler, reuse_cache=False)
    wall_s = time.perf_counter() - begin
    traced_peak_mb = tracemalloc.get_traced_memory()[1] / 2**20
    conn.send({"build_time_s": matrices.build_time_s, "wall_s": wall_s, "cached": matrices.cached,
               "n_pairs": matrices.n_pairs, "baseline_rss_mb": baseline_mb,
               "peak_rss_mb": _status_mb("VmHWM"), "traced_peak_mb": traced_peak_mb,
               "workers_peak_rss_mb": _peak_mb(resource.RUSAGE_CHILDREN) if workers > 1 else None})
    conn.close()


def measure_build(config: BenchConfig, instance, planner: str, *, workers: int, cache_dir: Path,
                  scheduler: str | None = None) -> dict:
    """Build ``instance``'s matrices with ``planner`` in a fresh process; its times and peak memory.

    Returns the build time (s), the wall time with the planner's construction, the process's resident
    memory before the build and its peak (MiB, ``VmHWM``), the peak of what Python and NumPy
    allocated during the build (``tracemalloc``; numba's own allocations are not traced), and the
    peak of the worker processes with ``workers > 1``. The matrices are built even when ``cache_dir``
    has them (same values; the build is what is measured) and stored there.
    """
    context = multiprocessing.get_context("spawn")
    receive, send = context.Pipe(duplex=False)
    child = context.Process(target=_build_child, args=(send, config.map, instance, planner, config.robot_radius_m,
                                                       workers, str(cache_dir), scheduler))
    child.start()
    send.close()
    try:
        result = receive.recv()
    except EOFError:
        child.join()
        raise RuntimeError(f"{instance.name}: the {planner} matrix build died (exit code {child.exitcode})") from None
    child.join()
    return result


def _solve_child(conn, job: Job, config: BenchConfig) -> None:
    outcomes = []
    LocalExecutor(1).run([job], config, lambda _, outcome: outcomes.append(outcome))
    conn.send((outcomes[0], _peak_mb(resource.RUSAGE_CHILDREN)))
    conn.close()


def solve_measured(job: Job, config: BenchConfig) -> tuple[SolveOutcome, float]:
    """One isolated solve by the harness, and the peak resident memory of its solver process (MiB).

    The solver's child is forked from the coordinator, so its peak includes the coordinator's resident
    memory at the fork (recorded beside it as ``coordinator_rss_mb``).
    """
    context = multiprocessing.get_context("fork")
    receive, send = context.Pipe(duplex=False)
    child = context.Process(target=_solve_child, args=(send, job, config))
    child.start()
    send.close()
    try:
        outcome, peak_mb = receive.recv()
    except EOFError:
        outcome, peak_mb = SolveOutcome("crashed", error="measuring process died"), float("nan")
    finally:
        child.join()
    return outcome, peak_mb


def exact_problem(problem: Problem, matrices) -> Problem:
    """``problem`` with the exact matrices and every other setting unchanged."""
    return Problem.from_matrices(f"{problem.name}-exact", problem.robots, problem.tasks, matrices.C_rt, matrices.C_t,
                                 matrices.C_tr, max_tasks=problem.max_tasks, max_distance=problem.max_distance,
                                 discount=problem.discount, distance_unit=problem.distance_unit, map=problem.map)


def _solve_record(study: str, matrices: str, job: Job, config: BenchConfig, exact: Problem | None) -> dict:
    inherited_mb = _status_mb("VmRSS")
    outcome, peak_mb = solve_measured(job, config)
    row = make_row(job, outcome, config)
    record = {key: row[key] for key in ("instance", "solver", "config_hash", "status", "solve_time_s",
                                         "max_distance_m", "total_distance_m", "lower_bound_m", "violations",
                                         "error", "routes", "concurrent_solves")}
    spec = parse_spec(job.instance)
    record.update(kind="solve", study=study, matrices=matrices, tasks=spec.n_tasks, robots=spec.n_robots,
                  solve_peak_rss_mb=peak_mb, coordinator_rss_mb=inherited_mb, finished_at=row["finished_at"])
    if exact is not None and row["routes"] is not None and row["status"] in ("ok", "infeasible"):
        on_exact = evaluate(exact, Solution(row["routes"]))
        record.update(exact_max_distance_m=on_exact.max_distance_m if on_exact.complete else None,
                      exact_feasible=on_exact.feasible)
    return record


def run_scaling(config: BenchConfig, records: StudyRecords, *, workers: int, cache_dir: Path,
                scheduler: str | None = None, note: Note | None = None) -> None:
    """The study of the module docstring over every size of ``config``, appended to ``records``."""
    note = note or (lambda text: None)
    if records.find(kind="provenance", study="scaling") is None:
        records.add({"kind": "provenance", "study": "scaling", "machine": machine(), "versions": versions(),
                     "workers": workers, "time_limit_s": config.time_limit_s, "budget_s": config.budget_s})
    pmap = load_map(config.map)
    stopped: dict[str, str] = {}
    for spec in (spec for group in config.groups for spec in group.names()):
        instance = draw_instance(pmap, spec, derive_seed(pmap.name, spec, 0), robot_radius_m=config.robot_radius_m)
        size = size_config(config, spec)
        for planner in MATRIX_PLANNERS if size.planner == config.planner else (size.planner,):
            if records.find(kind="matrix", instance=spec, planner=planner) is None:
                note(f"{spec}: {planner} matrices")
                built = measure_build(config, instance, planner, workers=workers, cache_dir=cache_dir,
                                      scheduler=scheduler)
                records.add({"kind": "matrix", "instance": spec, "planner": planner, "tasks": len(instance.tasks),
                             "robots": len(instance.robots), "workers": workers, **built})
        _reset_peak()
        inherited_mb = _status_mb("VmRSS")
        begin = time.perf_counter()
        jobs = pending_jobs(size, set(), cache_dir=cache_dir, workers=workers)
        if records.find(kind="problem", instance=spec) is None:
            records.add({"kind": "problem", "instance": spec, "lower_bound_m": jobs[0].lower_bound_m,
                         "problem_time_s": time.perf_counter() - begin, "matrices": size.planner,
                         "coordinator_rss_mb": inherited_mb, "problem_peak_rss_mb": _status_mb("VmHWM")})
        exact = jobs[0].problem if size.planner == "exact" else exact_problem(jobs[0].problem, build_cost_matrices(
            pmap, instance, "exact", robot_radius_m=config.robot_radius_m, workers=workers, cache_dir=cache_dir))
        for job in jobs:
            _one_size_solve(records, size, job, size.config_hash(job.entry), stopped, exact, note)
        del jobs, exact


def size_config(config: BenchConfig, spec: str) -> BenchConfig:
    """The grid of one size: trial 0 of ``spec``, on exact matrices past :data:`OVS_MAX_TASKS` tasks."""
    planner = config.planner if parse_spec(spec).n_tasks <= OVS_MAX_TASKS else "exact"
    return replace(config, groups=(Group.of("", instances=[spec]),), trials=1, planner=planner)


def _reset_peak() -> None:
    """Start this process's ``VmHWM`` afresh (``/proc/self/clear_refs``), so the next reading is one stage's."""
    try:
        with open("/proc/self/clear_refs", "w") as refs:
            refs.write("5")
    except OSError:  # not Linux, or not allowed: the peak then spans the earlier stages too
        pass


def _one_size_solve(records: StudyRecords, config: BenchConfig, job: Job, config_hash: str, stopped: dict[str, str],
                    exact: Problem, note: Note) -> None:
    """The OVS solve of ``job`` and, for a solver of the :data:`COMPARE_ROLE`, its exact-matrix solve."""
    label = job.entry.label
    runs = [(config.planner, job)]
    if COMPARE_ROLE in declared(registry.task_solver(job.entry.name), "roles") and config.planner != "exact":
        runs.append(("exact", replace(job, problem=exact)))
    for matrices, run in runs:
        key = {"kind": "solve", "study": "scaling", "instance": job.instance, "solver": label,
               "matrices": matrices, "config_hash": config_hash}
        found = records.find(**key) or records.find(**{**key, "kind": "skipped"})
        if found is None and label in stopped:
            spec = parse_spec(job.instance)
            found = records.add({**key, "kind": "skipped", "tasks": spec.n_tasks, "robots": spec.n_robots,
                                 "status": "skipped", "reason": stopped[label]})
        if found is None:
            note(f"{job.instance}: {label} on {matrices} matrices")
            found = records.add(_solve_record("scaling", matrices, run, config, exact))
        if matrices == config.planner and found["status"] != "ok" and label not in stopped:
            reason = found.get("reason") or f"{found['status']} at {job.instance}"
            stopped[label] = reason


def compare_on_table1(records: StudyRecords, *, time_limit_s: float, workers: int, cache_dir: Path,
                      note: Note | None = None) -> None:
    """OVS-planned against exact-planned plans of the solvers of the :data:`COMPARE_ROLE` on the Table I
    trial-0 draws.

    Both plans are evaluated on the exact lengths. Each instance appears once (T200R50 is in both of
    Table I's groups).
    """
    note = note or (lambda text: None)
    table1 = load_config("table1")
    config = replace(table1, trials=1, time_limit_s=time_limit_s,
                     solvers=tuple(SolverEntry(name, name) for name in solvers_with_role(COMPARE_ROLE)))
    pmap = load_map(config.map)
    seen = set()
    for job in pending_jobs(config, set(), cache_dir=cache_dir, workers=workers):
        if (job.instance, job.entry.label) in seen:
            continue
        seen.add((job.instance, job.entry.label))
        instance = draw_instance(pmap, job.instance, job.seed, robot_radius_m=config.robot_radius_m)
        exact = exact_problem(job.problem, build_cost_matrices(
            pmap, instance, "exact", robot_radius_m=config.robot_radius_m, workers=workers, cache_dir=cache_dir))
        for matrices, run in (("ovs", job), ("exact", replace(job, problem=exact))):
            key = {"kind": "solve", "study": "table1", "instance": job.instance, "solver": job.entry.label,
                   "matrices": matrices, "config_hash": job.config_hash}
            if records.find(**key) is None:
                note(f"Table I {job.instance}: {job.entry.label} on {matrices} matrices")
                records.add(_solve_record("table1", matrices, run, config, exact))


def solve_records(records: StudyRecords, study: str, config: BenchConfig | None = None) -> list[dict]:
    """The solve and skipped records of ``study`` (with ``config``'s settings, when given)."""
    hashes = None if config is None else {grid.config_hash(e) for grid in (config, replace(config, planner="exact"))
                                          for e in config.solvers}
    return [r for r in records.items if r.get("kind") in ("solve", "skipped") and r.get("study") == study
            and (hashes is None or r.get("config_hash") in hashes)]


def growth_exponent(tasks: np.ndarray, times_s: np.ndarray) -> float:
    """Least-squares slope of log(time) against log(tasks): time grows as ``tasks ** exponent``."""
    if len(tasks) < 2:
        return float("nan")
    return float(np.polyfit(np.log(tasks), np.log(times_s), 1)[0])
