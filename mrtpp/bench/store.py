"""The results store: one SQLite row per finished run, committed as soon as the run ends.

Only the coordinating process writes (workers return rows), so there is no write contention; WAL mode
lets ``mrtpp report`` read while a benchmark is running. A row is identified by
``(instance, trial, solver, config_hash)``; re-running a grid skips every identified row, so an
interrupted run resumes with nothing lost and nothing run twice.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

from mrtpp.errors import InputError

COLUMNS = {
    "instance": "TEXT NOT NULL",
    "trial": "INTEGER NOT NULL",
    "solver": "TEXT NOT NULL",
    "config_hash": "TEXT NOT NULL",
    "grp": "TEXT",
    "map": "TEXT",
    "planner": "TEXT",
    "seed": "INTEGER",
    "status": "TEXT NOT NULL",
    "solve_time_s": "REAL",
    "matrix_time_s": "REAL",
    "max_distance_m": "REAL",
    "total_distance_m": "REAL",
    "lower_bound_m": "REAL",
    "time_limit_s": "REAL",
    "budget_s": "REAL",
    "penalty_m": "REAL",
    "violations": "TEXT",
    "routes": "TEXT",
    "info": "TEXT",
    "error": "TEXT",
    "versions": "TEXT",
    "machine": "TEXT",
    "finished_at": "TEXT",
}
KEY = ("instance", "trial", "solver", "config_hash")
JSON_COLUMNS = ("violations", "routes", "info", "versions", "machine")


class ResultsStore:
    """``<results>/runs.sqlite``, table ``runs``."""

    def __init__(self, results_dir: str | Path) -> None:
        self.path = Path(results_dir) / "runs.sqlite"
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._db = sqlite3.connect(self.path)
        self._db.execute("PRAGMA journal_mode=WAL")
        columns = ", ".join(f"{name} {kind}" for name, kind in COLUMNS.items())
        self._db.execute(f"CREATE TABLE IF NOT EXISTS runs ({columns}, PRIMARY KEY ({', '.join(KEY)}))")
        self._db.execute("CREATE TABLE IF NOT EXISTS grids (name TEXT PRIMARY KEY, config TEXT NOT NULL)")
        self._db.commit()
        present = {record[1] for record in self._db.execute("PRAGMA table_info(runs)")}
        missing = sorted(set(COLUMNS) - present)
        if missing:
            raise InputError(f"{self.path}: store from an incompatible mrtpp version (no column '{missing[0]}'); "
                             "use another --results folder")

    def save_grid(self, name: str, config: dict) -> None:
        """Remember the grid ``name`` (its full configuration) so reports can be rebuilt from the store.

        A grid of the same name stored with other settings (map, planner, limits, problem parameters) is an
        :class:`InputError`: its rows would not compare. More trials or other solvers are fine.
        """
        known = self.grids().get(name)
        if known is not None:
            for key in sorted(set(known) | set(config)):
                if key not in ("trials", "solvers", "groups") and known.get(key) != config.get(key):
                    raise InputError(
                        f"{self.path}: holds grid '{name}' with {key} = {known.get(key)!r}, not "
                        f"{config.get(key)!r}; use another --results folder or the same settings")
        self._db.execute("INSERT OR REPLACE INTO grids (name, config) VALUES (?, ?)", (name, json.dumps(config)))
        self._db.commit()

    def grids(self) -> dict[str, dict]:
        """Every remembered grid, by name."""
        return {name: json.loads(config) for name, config in self._db.execute("SELECT name, config FROM grids")}

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> "ResultsStore":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def done_keys(self) -> set[tuple]:
        """Keys of every stored run."""
        return set(self._db.execute(f"SELECT {', '.join(KEY)} FROM runs"))

    def add(self, row: dict) -> None:
        """Insert one finished run and commit at once."""
        values = {name: row.get(name) for name in COLUMNS}
        for name in JSON_COLUMNS:
            if values[name] is not None and not isinstance(values[name], str):
                values[name] = json.dumps(values[name])
        names = ", ".join(values)
        marks = ", ".join("?" for _ in values)
        self._db.execute(f"INSERT OR REPLACE INTO runs ({names}) VALUES ({marks})", tuple(values.values()))
        self._db.commit()

    def rows(self) -> list[dict]:
        """Every stored run as a dict, JSON columns decoded."""
        cursor = self._db.execute(f"SELECT {', '.join(COLUMNS)} FROM runs ORDER BY rowid")
        out = []
        for record in cursor:
            row = dict(zip(COLUMNS, record))
            for name in JSON_COLUMNS:
                if row[name] is not None:
                    row[name] = json.loads(row[name])
            out.append(row)
        return out
