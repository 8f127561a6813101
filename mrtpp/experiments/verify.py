"""``mrtpp report --verify N``: rerun stored deterministic runs and check they give the same routes.

A stored run is deterministic when its solver is not an anytime search (whose result depends on how far
its wall-clock budget got) and it answered (``ok`` or ``infeasible``). The rerun rebuilds the same
problem (same draw, the cached matrices, the same limits), solves it in an isolated child with the same
settings and seed, exactly as the benchmark did, and compares the routes. Rows are sampled round-robin
over solvers, instances and trials so a small ``N`` still touches every solver.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from itertools import zip_longest
from pathlib import Path
from typing import Callable

from mrtpp.core import registry
from mrtpp.harness.config import BenchConfig, RunKey, config_from_dict, grid_rows
from mrtpp.harness.executors import LocalExecutor
from mrtpp.experiments.grid import pending_jobs
from mrtpp.core.solver import declared

ANSWERED = ("ok", "infeasible")


@dataclass(frozen=True)
class Check:
    """One rerun: the stored row's key, whether the routes came back the same, and what differed."""

    instance: str
    trial: int
    solver: str
    same: bool
    detail: str


def deterministic_rows(config: BenchConfig, rows: list[dict]) -> list[dict]:
    """The grid's answered runs of solvers that are not anytime searches, interleaved by solver."""
    anytime = {e.label for e in config.solvers if declared(registry.task_solver(e.name), "anytime")}
    per_solver: dict[str, dict[tuple, dict]] = {}
    for row in grid_rows(config, rows):
        if row["status"] in ANSWERED and row["solver"] not in anytime:
            key = (row["instance"], row["trial"], row["config_hash"])
            per_solver.setdefault(row["solver"], {})[key] = row  # an instance of two groups is one run
    order = [sorted(mine.values(), key=lambda r: (r["trial"], r["instance"])) for mine in per_solver.values()]
    return [row for batch in zip_longest(*order) for row in batch if row is not None]


def verify(config: BenchConfig, rows: list[dict], *, sample: int, cache_dir: Path | None, workers: int,
           on_check: Callable[[Check], None] | None = None) -> list[Check]:
    """Rerun up to ``sample`` of :func:`deterministic_rows` one at a time; return every comparison."""
    chosen = deterministic_rows(config, rows)[:sample]
    keys = {RunKey.of(r) for r in grid_rows(config, rows)}
    stored = {RunKey.of(r): r for r in chosen}
    jobs = pending_jobs(config, keys - set(stored), cache_dir=cache_dir, workers=workers)
    checks = []

    def finished(job, outcome) -> None:
        row = stored[job.key]
        if outcome.status != "returned":
            check = Check(job.instance, job.trial, job.entry.label, False, f"rerun {outcome.status}: {outcome.error}")
        elif outcome.routes == row["routes"]:
            check = Check(job.instance, job.trial, job.entry.label, True, "same routes")
        else:
            moved = sum(a != b for a, b in zip_longest(outcome.routes, row["routes"]))
            check = Check(job.instance, job.trial, job.entry.label, False, f"{moved} route(s) differ")
        checks.append(check)
        if on_check:
            on_check(check)

    LocalExecutor(1).run(jobs, config, finished)
    return checks


def verify_grids(grids: dict[str, dict], rows: list[dict], *, sample: int, cache_dir: Path | None,
                 workers: int | None = None, on_check: Callable[[str, Check], None] | None = None) -> tuple[int, int]:
    """:func:`verify` every stored grid (name to stored config), by name: ``(reruns, reruns that differed)``.

    ``workers`` builds the matrices (default: every core); ``on_check(grid, check)`` follows every rerun.
    """
    workers = workers or os.cpu_count() or 1
    failed = checked = 0
    for name, data in sorted(grids.items()):
        def report(check: Check, grid: str = name) -> None:
            if on_check:
                on_check(grid, check)
        checks = verify(config_from_dict(data), rows, sample=sample, cache_dir=cache_dir, workers=workers,
                        on_check=report)
        checked += len(checks)
        failed += sum(not c.same for c in checks)
    return checked, failed
