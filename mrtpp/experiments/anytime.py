"""Quality against time: the anytime solvers at several budgets beside the auction.

An anytime scenario (``mrtpp/scenarios/anytime.toml``) names its sources: benchmark grids (Table I, a
family grid, the literature grid) and some instances of each, trial 0 of a draw or a problem file, solved
under the grid's map, planner, problem parameters and failure limit (the same problems and cached cost
matrices as the grid's own study). It gives the search budgets and seeds of the anytime solvers, and the
solvers shown beside them, which run once per instance (seed 0; those not registered are left out).

Every solve goes through the benchmark harness: :func:`~mrtpp.experiments.grid.pending_jobs` builds the
problems, :class:`~mrtpp.harness.executors.LocalExecutor` runs each solve in its own child process, warmed
up before its clock starts and killed at the failure limit, and :func:`~mrtpp.experiments.grid.make_row`
scores it with :func:`mrtpp.core.problem.evaluate`. Every draw is trial 0; a solve's seed is
its job's ``solver_seed``. Each finished solve goes to the results
store at once (:class:`mrtpp.store.records.StudyRecords`); a rerun skips what is recorded with the same
settings.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

from mrtpp.core import registry
from mrtpp.harness.config import BenchConfig, RunKey, SolverEntry, load_config, read_scenario
from mrtpp.harness.executors import LocalExecutor
from mrtpp.harness.isolation import SolveOutcome
from mrtpp.experiments.grid import Job, make_row, pending_jobs
from mrtpp.core.provenance import machine, versions
from mrtpp.store.records import StudyRecords
from mrtpp.core.study import check_kind
from mrtpp.core.errors import InputError
from mrtpp.core.solver import declared

Note = Callable[[str], None]

RECORD_KEYS = {"provenance": ("study",),
               "solve": ("study", "instance", "solver", "matrices", "budget_s", "seed", "config_hash")}
"""The fields that identify each kind of record the study stores (:attr:`mrtpp.core.study.Study.record_keys`)."""


@dataclass(frozen=True)
class Source:
    """Some instances of one benchmark grid, solved under its map, planner, problem parameters and limit.

    Attributes
    ----------
    grid : the grid (Table I, a family grid, the literature grid, any grid scenario).
    instances : the names the grid stores them under (``T200R20``, ``clustered-T200R20``, ``mtsp100_3``);
        trial 0 of each draw.
    """

    grid: BenchConfig
    instances: tuple[str, ...]

    def skipped(self, grid: BenchConfig) -> set[RunKey]:
        """The keys of the cells of ``grid`` (this source's grid, one trial) that are not of these instances."""
        wanted = set(self.instances)
        return {cell.key for cell in grid.cells() if cell.instance not in wanted}


@dataclass(frozen=True)
class AnytimeConfig:
    """What an anytime scenario (``mrtpp/scenarios/anytime.toml``) says (see the module docstring).

    Attributes
    ----------
    sources : the grids and the instances of each that are solved.
    budgets_s : search budgets of the anytime solvers, in seconds.
    seeds : seeds of every anytime solve.
    anytime : anytime solvers (``anytime = True`` in their class), run at every budget and seed.
    beside : solvers run once per draw for comparison (registered ones only).
    """

    sources: tuple[Source, ...]
    budgets_s: tuple[float, ...]
    seeds: tuple[int, ...]
    anytime: tuple[str, ...]
    beside: tuple[str, ...]

    @property
    def instances(self) -> tuple[str, ...]:
        """Every instance name, source by source."""
        return tuple(name for source in self.sources for name in source.instances)


_KEYS = {"sources", "budgets_s", "seeds", "anytime", "beside"}
_ONE_SOURCE = {"grid", "instances"}


def _source(path: Path, data: dict, where: str) -> Source:
    """One ``[[sources]]`` table (or the top-level ``grid`` and ``instances`` of a one-source scenario)."""
    unknown = sorted(set(data) - _ONE_SOURCE)
    if unknown:
        raise InputError(f"{path}: unknown key '{unknown[0]}' in {where}")
    missing = sorted(_ONE_SOURCE - set(data))
    if missing:
        raise InputError(f"{path}: {where} needs '{missing[0]}'")
    grid = load_config(data["grid"])
    names = set()
    for group in grid.groups:
        names.update(group.names())
    instances = tuple(str(name) for name in data["instances"])
    for name in instances:
        if name not in names:
            raise InputError(f"{path}: instance '{name}' of {where} is not in grid '{grid.name}' "
                             f"(its instances: {', '.join(sorted(names))})")
    return Source(grid, instances)


def load_anytime(path: str | Path) -> AnytimeConfig:
    """Read an anytime scenario; a bare name such as ``anytime`` means ``mrtpp/scenarios/anytime.toml``.

    Its instances come from ``[[sources]]`` tables (``grid`` and ``instances`` each), or, for one
    source, from top-level ``grid`` and ``instances`` keys.
    """
    path, data = read_scenario(path)
    check_kind(path, data, "anytime")
    unknown = sorted(set(data) - _KEYS - _ONE_SOURCE - {"kind"})
    if unknown:
        raise InputError(f"{path}: unknown key '{unknown[0]}'")
    missing = sorted(_KEYS - {"beside", "sources"} - set(data))
    if missing:
        raise InputError(f"{path}: needs '{missing[0]}'")
    if "sources" in data and set(data) & _ONE_SOURCE:
        raise InputError(f"{path}: give the instances either in [[sources]] or as top-level 'grid' and "
                         "'instances', not both")
    if "sources" in data:
        sources = tuple(_source(path, table, f"source {number}")
                        for number, table in enumerate(data["sources"], start=1))
    else:
        sources = (_source(path, {key: data[key] for key in _ONE_SOURCE if key in data}, "the scenario"),)
    if not sources:
        raise InputError(f"{path}: 'sources' is empty")
    budgets = tuple(float(b) for b in data["budgets_s"])
    for source in sources:
        bad = [b for b in budgets if not 0 < b < source.grid.time_limit_s]
        if bad:
            raise InputError(f"{path}: budget {bad[0]:g} s must be positive and below the failure limit of "
                             f"grid '{source.grid.name}' ({source.grid.time_limit_s:g} s)")
    anytime = tuple(str(name) for name in data["anytime"])
    for name in anytime:
        if not declared(registry.task_solver(name), "anytime"):
            raise InputError(f"{path}: solver '{name}' in 'anytime' is not an anytime search")
    beside = tuple(str(name) for name in data.get("beside", []) if str(name) in registry.solvers)
    return AnytimeConfig(sources, budgets, tuple(int(s) for s in data["seeds"]), anytime, beside)


def solver_entries(config: AnytimeConfig) -> list[tuple[SolverEntry, float | None, tuple[int, ...]]]:
    """Every solver column: its entry (the budget in its settings), the budget and the seeds it runs."""
    columns = [(SolverEntry(name, name, {"budget_s": budget}), budget, config.seeds)
               for budget in config.budgets_s for name in config.anytime]
    # a solver beside them runs as it is: one that could take a budget (auction-ls) is given none of the
    # study's, so its own default stops it
    return columns + [(SolverEntry(name, name, {"budget_s": None} if _takes_budget(name) else {}), None, (0,))
                      for name in config.beside]


def _takes_budget(name: str) -> bool:
    return bool(declared(registry.task_solver(name), "anytime"))


def run_anytime(config: AnytimeConfig, records: StudyRecords, *, workers: int, cache_dir: Path,
                note: Note | None = None) -> None:
    """Every solve of ``config`` not yet in ``records``, appended as it finishes, source by source.

    ``workers`` solves run at a time (each solver is single-threaded: 1 per core at most for honest
    timings). Each record holds the source grid, instance, problem hash, solver, budget (``None`` for the
    solvers beside), seed, status, solve time, largest route and lower bound, and the machine's load
    average when the solve finished.
    """
    note = note or (lambda text: None)
    if records.find(kind="provenance", study="anytime") is None:
        records.add({"kind": "provenance", "study": "anytime", "machine": machine(), "versions": versions(),
                     "workers": workers, "time_limit_s": max(s.grid.time_limit_s for s in config.sources),
                     "load_start": os.getloadavg()})
    columns = sorted(solver_entries(config), key=lambda column: column[1] or 0.0)
    for source in config.sources:
        grid = replace(source.grid, trials=1, solvers=tuple(entry for entry, _, _ in columns))
        problems = {job.instance: job for job in pending_jobs(grid, source.skipped(grid), cache_dir=cache_dir,
                                                               workers=workers)}
        jobs: list[Job] = []
        for entry, budget, seeds in columns:
            for name in source.instances:
                base = problems[name]
                for seed in seeds:
                    job = replace(base, solver_seed=seed, entry=entry, settings=grid.solver_settings(entry),
                                  config_hash=grid.config_hash(entry))
                    if records.find(**_key(job, budget)) is None:
                        jobs.append(job)
        note(f"anytime: {len(jobs)} solves to do on grid '{grid.name}'")
        LocalExecutor(workers).run(jobs, grid, _recorder(grid, records, note))


def _recorder(grid: BenchConfig, records: StudyRecords, note: Note):
    """The executor's callback: score a finished solve with the grid's rules and store its record."""
    def finished(job: Job, outcome: SolveOutcome) -> None:
        row = make_row(job, outcome, grid)
        budget = job.entry.settings.get("budget_s")
        record = {**_key(job, budget), "grid": grid.name, "problem_hash": job.problem_hash,
                  "status": row["status"], "solve_time_s": row["solve_time_s"],
                  "max_distance_m": row["max_distance_m"], "lower_bound_m": row["lower_bound_m"],
                  "violations": row["violations"], "error": row["error"],
                  "stopped_by": outcome.ended.as_info().get("stopped_by"), "load": os.getloadavg(),
                  "finished_at": row["finished_at"]}
        records.add(record)
        note(f"{job.instance} {job.entry.label} budget {budget} seed {job.solver_seed}: {row['status']}, "
             f"{row['max_distance_m']:.1f} m in {row['solve_time_s']:.3f} s")
    return finished


def _key(job: Job, budget: float | None) -> dict:
    return {"kind": "solve", "study": "anytime", "instance": job.instance, "solver": job.entry.label,
            "budget_s": budget, "seed": job.solver_seed, "config_hash": job.config_hash}


def solve_records(records: StudyRecords, config: AnytimeConfig) -> list[dict]:
    """The solve records of ``config`` (its instances, solvers and budgets, under each source's grid)."""
    wanted = {(name, source.grid.config_hash(entry)) for source in config.sources for name in source.instances
              for entry, _, _ in solver_entries(config)}
    return [r for r in records.items if r.get("kind") == "solve" and r.get("study") == "anytime"
            and (r["instance"], r["config_hash"]) in wanted]
