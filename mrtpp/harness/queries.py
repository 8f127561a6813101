"""Timed path queries: the one timing loop of every path-planner measurement, and ``mrtpp paths``.

:func:`timed_queries` is how the Fig. 3 experiment (:mod:`mrtpp.experiments.paths`), ``mrtpp paths`` and
``mrtpp neural-astar timing`` time a planner: one untimed warm-up query (the first pair, so compiled
kernels and lazily built structures are ready), then each ``plan`` call alone with
``time.perf_counter``. Building the planner is never timed, and whatever the caller does with a query
(auditing the path, recording it) happens between the timed calls, outside the clock.
"""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator, Sequence

import numpy as np

from mrtpp.core import registry
from mrtpp.planning.base import declared
from mrtpp.planning.cases import PathCases
from mrtpp.planning.check import ShapelyCollisionCheck


@dataclass(frozen=True)
class Query:
    """One timed ``plan`` call: the pair's index, the path (``None``: no path) and the planner's statistics."""

    case: int
    path: object
    time_ms: float
    expansions: int | None
    encoder_ms: float | None


def timed_queries(planner, starts: Sequence, goals: Sequence) -> Iterator[Query]:
    """Warm ``planner`` up on the first pair now (untimed), then time each pair's ``plan`` call as it is iterated.

    ``expansions`` and ``encoder_ms`` are the planner's ``last_expansions`` and ``last_encoder_ms``
    (:func:`mrtpp.planning.base.declared`), read after the clock stopped.
    """
    planner.plan(starts[0], goals[0])
    return _timed(planner, starts, goals)


def _timed(planner, starts: Sequence, goals: Sequence) -> Iterator[Query]:
    for case, (start, goal) in enumerate(zip(starts, goals)):
        begin = time.perf_counter()
        path = planner.plan(start, goal)
        time_ms = 1000.0 * (time.perf_counter() - begin)
        yield Query(case, path, time_ms, declared(planner, "last_expansions"), declared(planner, "last_encoder_ms"))


CASE_COLUMNS = ["case", "planner", "length_m", "time_ms", "waypoints", "collision_free", "status", "expansions"]


def plan_cases(pmap, cases: PathCases, names: list[str],
               progress: Callable[[str, int, int], None] | None = None) -> list[dict]:
    """``mrtpp paths``: every case with each planner (default settings), one row of :data:`CASE_COLUMNS` each.

    Values are as written to the CSV (lengths to 3 decimals, times to 4; ``collision_free`` the shapely
    audit's verdict, empty without a path; ``expansions`` empty for planners without a node search).
    ``progress(name, done, total)`` is called once a planner is warmed up (``done = 0``) and after every query.
    """
    checker = ShapelyCollisionCheck(pmap, cases.robot_radius_m)
    classes = {name: registry.path_planner(name) for name in names}
    rows = []
    for name, cls in classes.items():
        planner = cls(pmap, robot_radius_m=cases.robot_radius_m)
        queries = timed_queries(planner, cases.starts, cases.goals)
        if progress is not None:
            progress(name, 0, len(cases.starts))
        for query in queries:
            path, ok = query.path, query.path is not None
            rows.append({
                "case": query.case, "planner": name,
                "length_m": f"{path.length_m:.3f}" if ok else "",
                "time_ms": f"{query.time_ms:.4f}", "waypoints": len(path.points) if ok else 0,
                "collision_free": checker.path_collision_free(path.points) if ok else "",
                "status": "ok" if ok else "failed",
                "expansions": "" if query.expansions is None else query.expansions,
            })
            if progress is not None:
                progress(name, query.case + 1, len(cases.starts))
    return rows


def write_case_rows(rows: list[dict], out_file: str | Path) -> Path:
    """The rows of :func:`plan_cases` as a CSV file (its folder made if needed)."""
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    with out_file.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return out_file


def case_summaries(rows: list[dict], names: list[str]) -> list[str]:
    """One line per planner name of ``names``: median and mean time, mean length, failures and collisions."""
    lines = []
    for name in names:
        mine = [r for r in rows if r["planner"] == name]
        times = np.array([float(r["time_ms"]) for r in mine])
        lengths = np.array([float(r["length_m"]) for r in mine if r["status"] == "ok"])
        collisions = sum(1 for r in mine if r["collision_free"] is False)
        failed = sum(1 for r in mine if r["status"] != "ok")
        lines.append(f"{name:6s} {len(mine)} cases: median {np.median(times):.3f} ms, mean {times.mean():.3f} ms, "
                     f"mean length {lengths.mean() if len(lengths) else float('nan'):.2f} m, "
                     f"{failed} failed, {collisions} colliding")
    return lines
