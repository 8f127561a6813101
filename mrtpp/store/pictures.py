"""The data of the grids' route pictures, in table ``route_pictures`` of the results store.

A grid's report draws one run's routes along their collision-free paths (``<grid>-routes.png``,
:func:`mrtpp.harness.routes.picture_run` says which run). Drawing them takes the run's depots and tasks
and the path of every leg, which only a path planner gives; so the grid run plans them once, when it
ends (:func:`store_route_pictures`), and stores them with the run, keyed like it. The report reads them
back and plans nothing; ``mrtpp store upgrade`` plans them for a store written before the table existed.
"""

from __future__ import annotations

import json

import numpy as np

from mrtpp.harness.config import BenchConfig, RunKey, grid_rows
from mrtpp.harness.routes import PictureRun, RoutePicture, picture_run, plan_route_picture

PICTURES_TABLE = ("CREATE TABLE IF NOT EXISTS route_pictures (instance TEXT NOT NULL, trial INTEGER NOT NULL, "
                  "solver TEXT NOT NULL, config_hash TEXT NOT NULL, robots TEXT NOT NULL, tasks TEXT NOT NULL, "
                  "legs TEXT NOT NULL, PRIMARY KEY (instance, trial, solver, config_hash))")
"""One row per pictured run, under the run's key; ``robots``, ``tasks`` and ``legs`` are JSON (metres)."""


def write_picture(db, key: RunKey, picture: RoutePicture) -> None:
    """Store ``picture`` under run ``key`` (replacing a stored one), uncommitted."""
    legs = [[leg.tolist() for leg in route] for route in picture.legs]
    db.execute("INSERT OR REPLACE INTO route_pictures VALUES (?, ?, ?, ?, ?, ?, ?)",
               (*key, json.dumps(picture.robots.tolist()), json.dumps(picture.tasks.tolist()), json.dumps(legs)))


def read_picture(db, key: RunKey) -> RoutePicture | None:
    """The picture stored under run ``key``, or ``None``."""
    found = db.execute("SELECT robots, tasks, legs FROM route_pictures WHERE instance = ? AND trial = ? AND "
                       "solver = ? AND config_hash = ?", tuple(key)).fetchone()
    if found is None:
        return None
    robots, tasks, legs = (json.loads(text) for text in found)
    return RoutePicture(np.asarray(robots, dtype=np.float64).reshape(-1, 2),
                        np.asarray(tasks, dtype=np.float64).reshape(-1, 2),
                        tuple(tuple(np.asarray(leg, dtype=np.float64).reshape(-1, 2) for leg in route)
                              for route in legs))


def stored_keys(db) -> set[RunKey]:
    """The keys of every run with a stored picture."""
    return {RunKey(*key) for key in db.execute("SELECT instance, trial, solver, config_hash FROM route_pictures")}


def missing_pictures(configs: list[BenchConfig], rows: list[dict], stored: set[RunKey]
                     ) -> list[tuple[BenchConfig, PictureRun]]:
    """The grids of ``configs`` whose pictured run (among the stored ``rows``) has no picture in ``stored``,
    each with that run, every run once."""
    missing = {}
    for config in configs:
        run = picture_run(config, grid_rows(config, rows))
        if run is not None and run.key not in stored:
            missing.setdefault(run.key, (config, run))
    return list(missing.values())


def store_route_pictures(store, configs: list[BenchConfig]) -> int:
    """Plan and store the picture of every grid of ``configs`` whose pictured run has none yet, in the open
    :class:`~mrtpp.store.results.ResultsStore` ``store`` (each committed at once); how many were stored."""
    missing = missing_pictures(configs, store.rows(), store.route_picture_keys())
    for config, run in missing:
        store.add_route_picture(run.key, plan_route_picture(config, run))
    return len(missing)
