"""The results store: one SQLite row per finished run, committed as soon as the run ends.

Only the coordinating process writes (workers return rows), and only one coordinator at a time: it holds
an exclusive lock on ``runs.sqlite.lock`` (:class:`CoordinatorLock`, taken before the database is opened),
and a second one is refused with one line without touching the database. WAL mode lets ``mrtpp report`` read while a benchmark is running. A row is identified by
``(instance, trial, solver, config_hash)``; re-running a grid skips every identified row, so an
interrupted run resumes with nothing lost and nothing run twice.

Grids are stored by name with their configuration and identity digest
(:meth:`mrtpp.harness.config.BenchConfig.identity`). The schema version is SQLite's ``user_version``; a
store of schema 0 (mrtpp before grid identities) or 1 (before the route pictures' table,
:mod:`mrtpp.store.pictures`) is converted by ``mrtpp store upgrade`` (:func:`upgrade_store`), a file that
is not a store, or a newer one, is an :class:`InputError`.
"""

from __future__ import annotations

import fcntl
import json
import os
import sqlite3
from contextlib import contextmanager
from pathlib import Path
from typing import TypedDict, get_args, get_type_hints

from mrtpp.harness.config import RunKey, extended_grid
from mrtpp.store.records import (RECORDS_TABLE, STUDIES_TABLE, RecordKeys, StudyInfo, StudyRecords, remember_study,
                                 stored_studies)
from mrtpp.store.best_known import BestKnown
from mrtpp.store.pictures import PICTURES_TABLE, RoutePicture, read_picture, stored_keys, write_picture
from mrtpp.core.digests import json_digest
from mrtpp.core.errors import InputError

SCHEMA_VERSION = 2
FAILED_STATUSES = ("timeout", "crashed")  # runs `--retry-failed` redoes; infeasible results are answers
class RunRow(TypedDict):
    """One stored run (a row of table ``runs``): what :func:`mrtpp.experiments.grid.make_row` returns and
    :meth:`ResultsStore.rows` reads back (the JSON columns decoded). The table's columns are these fields."""

    instance: str
    trial: int
    solver: str
    config_hash: str
    grp: str | None
    map: str | None
    planner: str | None
    seed: int | None
    problem_hash: str | None
    status: str
    solve_time_s: float | None
    concurrent_solves: int | None
    matrix_time_s: float | None
    max_distance_m: float | None
    total_distance_m: float | None
    lower_bound_m: float | None
    time_limit_s: float | None
    budget_s: float | None
    penalty_m: float | None
    violations: list | None
    routes: list | None
    info: dict | None
    error: str | None
    versions: dict | None
    machine: dict | None
    finished_at: str | None


_SQL_TYPES = {str: "TEXT", int: "INTEGER", float: "REAL", list: "TEXT", dict: "TEXT"}


def _sql_type(hint) -> str:
    kind = next(arg for arg in (get_args(hint) or (hint,)) if arg is not type(None))
    return _SQL_TYPES[kind] + (" NOT NULL" if hint in (str, int) else "")


COLUMNS = {name: _sql_type(hint) for name, hint in get_type_hints(RunRow).items()}
"""Each column of table ``runs`` and its SQL type, from :class:`RunRow`."""
KEY = ("instance", "trial", "solver", "config_hash")
JSON_COLUMNS = tuple(name for name, hint in get_type_hints(RunRow).items()
                     if {list, dict} & set(get_args(hint) or (hint,)))
_GRIDS = "CREATE TABLE IF NOT EXISTS grids (name TEXT PRIMARY KEY, config TEXT NOT NULL, identity TEXT NOT NULL)"
_BEST = ("CREATE TABLE IF NOT EXISTS best_known (problem_hash TEXT PRIMARY KEY, instance TEXT NOT NULL, "
         "max_distance_m REAL NOT NULL, routes TEXT NOT NULL, solver TEXT NOT NULL, found_at TEXT NOT NULL)")


def _connect(path: Path) -> tuple[sqlite3.Connection, int, set[str]]:
    """Open ``path`` and check it page by page; return the connection, its schema version and its tables."""
    try:
        db = sqlite3.connect(path, timeout=30.0)
        check = db.execute("PRAGMA quick_check(1)").fetchone()[0]
        if check != "ok":
            raise sqlite3.DatabaseError(check)
        version = db.execute("PRAGMA user_version").fetchone()[0]
        tables = {name for (name,) in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    except sqlite3.DatabaseError as err:
        raise InputError(f"{path}: not a readable mrtpp results store ({err}); move it away or use another "
                         "--results folder") from None
    return db, version, tables


_HELD_LOCKS: list = []
"""Lock files this process holds; a forked child (a solver) closes its copies at once."""


def _close_inherited_locks() -> None:
    while _HELD_LOCKS:
        _HELD_LOCKS.pop().close()


os.register_at_fork(after_in_child=_close_inherited_locks)


class CoordinatorLock:
    """The exclusive right to write ``<results>/runs.sqlite``: a ``flock`` on ``runs.sqlite.lock``.

    Held while the context is open; the kernel releases it if the process dies, so a killed run never
    leaves a stale lock. Forked solver processes do not keep it: an ``flock`` belongs to the open file,
    which a fork shares, so a solver still running after its coordinator was killed would otherwise hold
    the lock until it ends. The file names the holder's process id for the refusal message.

    Raises
    ------
    InputError
        On entry, when another coordinator (an ``mrtpp bench`` or ``reproduce`` on the same folder) holds it.
    """

    def __init__(self, results_dir: str | Path) -> None:
        self.path = Path(results_dir) / "runs.sqlite.lock"
        self._handle = None

    def __enter__(self) -> "CoordinatorLock":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        handle = open(self.path, "a+")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "another process"
            handle.close()
            raise InputError(f"{self.path.with_suffix('')}: in use by another mrtpp run ({holder}); wait for it to "
                             "finish or use another --results folder") from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"pid {os.getpid()}")
        handle.flush()
        self._handle = handle
        _HELD_LOCKS.append(handle)
        return self

    def __exit__(self, *exc) -> None:
        _HELD_LOCKS.remove(self._handle)
        self._handle.close()
        self._handle = None


def plain_json(value):
    """What a solver's ``info`` may hold beside JSON's own types, as JSON can store it: a NumPy scalar or
    array (``np.int64(3)``, ``np.float32``) as its Python value, anything else as its ``repr``, so no
    value a plug-in returns can stop the run from being stored."""
    if hasattr(value, "tolist"):
        return value.tolist()
    return repr(value)


class ResultsStore:
    """``<results>/runs.sqlite``: tables ``runs``, ``grids``, ``best_known`` and ``route_pictures`` of the grids,
    ``records`` and ``studies`` of the other studies (:mod:`mrtpp.store.records`); created on first use.

    Raises
    ------
    InputError
        The file is not an SQLite database, is of an older schema (names ``mrtpp store upgrade``) or a
        newer one, or lacks a column this version writes.
    """

    def __init__(self, results_dir: str | Path) -> None:
        self.path = Path(results_dir) / "runs.sqlite"
        if self.path.exists():
            self._db, version, tables = _connect(self.path)
            if tables and version < SCHEMA_VERSION:
                self._db.close()
                raise InputError(f"{self.path}: store of an earlier mrtpp (schema {version}); convert it with "
                                 f"`mrtpp store upgrade --results {self.path.parent}`")
            if version > SCHEMA_VERSION:
                self._db.close()
                raise InputError(f"{self.path}: store of a newer mrtpp (schema {version}, this one reads "
                                 f"{SCHEMA_VERSION}); upgrade mrtpp or use another --results folder")
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._db, _, tables = _connect(self.path)
        try:
            self._db.execute("PRAGMA journal_mode=WAL")
            if not tables:
                columns = ", ".join(f"{name} {kind}" for name, kind in COLUMNS.items())
                self._db.execute(f"CREATE TABLE runs ({columns}, PRIMARY KEY ({', '.join(KEY)}))")
                self._db.execute(_GRIDS)
                self._db.execute(_BEST)
                self._db.execute(PICTURES_TABLE)
                self._db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
                self._db.commit()
            present = {record[1] for record in self._db.execute("PRAGMA table_info(runs)")}
        except sqlite3.OperationalError as err:
            self._db.close()
            raise InputError(f"{self.path}: cannot open the store ({err})") from None
        missing = sorted(set(COLUMNS) - present)
        if missing:
            self._db.close()
            raise InputError(f"{self.path}: store from an incompatible mrtpp version (no column '{missing[0]}'); "
                             "use another --results folder")

    def claim_grid(self, name: str, config: dict, identity: str) -> str:
        """Store grid ``name`` with its configuration; return the name it is stored under.

        A grid of that name with another identity (other settings, or another map under the same file
        name) is left alone: this one becomes ``<name>-<identity[:6]>``. More trials, solvers or
        instances only extend a grid.
        """
        known = self._db.execute("SELECT identity, config FROM grids WHERE name = ?", (name,)).fetchone()
        if known is not None and known[0] != identity:
            name = f"{name}-{identity[:6]}"
            known = self._db.execute("SELECT identity, config FROM grids WHERE name = ?", (name,)).fetchone()
        if known is not None:
            config = extended_grid(json.loads(known[1]), config)
        self._db.execute("INSERT OR REPLACE INTO grids (name, config, identity) VALUES (?, ?, ?)",
                         (name, json.dumps(config), identity))
        self._db.commit()
        return name

    def grids(self) -> dict[str, dict]:
        """Every remembered grid's configuration, by name."""
        return {name: json.loads(config) for name, config in self._db.execute("SELECT name, config FROM grids")}

    def _study_tables(self) -> None:
        """Create the tables of the other studies on their first use (a grid-only store stays as it is)."""
        self._db.execute(RECORDS_TABLE)
        self._db.execute(STUDIES_TABLE)
        self._db.commit()

    def study_records(self, name: str, keys: RecordKeys | None = None) -> StudyRecords:
        """The records of study ``name`` (:mod:`mrtpp.store.records`), to read, and to extend with records
        of the kinds ``keys`` declares (the study's :attr:`~mrtpp.core.study.Study.record_keys`)."""
        self._study_tables()
        return StudyRecords(self._db, name, keys)

    def remember_study(self, info: StudyInfo, commit: bool = True) -> None:
        """Remember study ``info.name``'s kind, scenario and provenance (for ``mrtpp report``)."""
        self._study_tables()
        remember_study(self._db, info, commit)

    @contextmanager
    def transaction(self):
        """Yield the connection for writes that commit together at the end, or not at all on an error."""
        self._study_tables()
        try:
            yield self._db
        except BaseException:
            self._db.rollback()
            raise
        self._db.commit()

    def studies(self) -> dict[str, StudyInfo]:
        """Every study of the store that is not a grid, by name."""
        tables = {name for (name,) in self._db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        return stored_studies(self._db) if "studies" in tables else {}

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> "ResultsStore":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def done_keys(self, *, redo_failed: bool = False, redo_shared: bool = False) -> set[RunKey]:
        """Keys of every stored run; with ``redo_failed``, without the timeouts and crashes; with
        ``redo_shared``, without the runs that ran beside another solve (``concurrent_solves`` above 1)."""
        query, where, values = f"SELECT {', '.join(KEY)} FROM runs", [], []
        if redo_failed:
            where.append(f"status NOT IN ({', '.join('?' for _ in FAILED_STATUSES)})")
            values.extend(FAILED_STATUSES)
        if redo_shared:
            where.append("COALESCE(concurrent_solves, 1) <= 1")
        if where:
            query += " WHERE " + " AND ".join(where)
        return {RunKey(*key) for key in self._db.execute(query, values)}

    def add(self, row: RunRow) -> None:
        """Insert one finished run (replacing a stored run of the same key) and commit at once."""
        values = {name: row.get(name) for name in COLUMNS}
        for name in JSON_COLUMNS:
            if values[name] is not None and not isinstance(values[name], str):
                values[name] = json.dumps(values[name], default=plain_json)
        names = ", ".join(values)
        marks = ", ".join("?" for _ in values)
        self._db.execute(f"INSERT OR REPLACE INTO runs ({names}) VALUES ({marks})", tuple(values.values()))
        self._db.commit()

    def offer_best(self, entry: BestKnown) -> bool:
        """Keep ``entry`` as its instance's best-known solution if it beats the stored one; say whether."""
        known = self._db.execute("SELECT max_distance_m FROM best_known WHERE problem_hash = ?",
                                 (entry.problem_hash,)).fetchone()
        if known is not None and not entry.max_distance_m < known[0]:
            return False
        self._db.execute("INSERT OR REPLACE INTO best_known VALUES (?, ?, ?, ?, ?, ?)",
                         (entry.problem_hash, entry.instance, entry.max_distance_m, json.dumps(entry.routes),
                          entry.solver, entry.found_at))
        self._db.commit()
        return True

    def best_known(self) -> dict[str, BestKnown]:
        """Every stored best-known solution, by problem hash."""
        cursor = self._db.execute("SELECT problem_hash, instance, max_distance_m, routes, solver, found_at "
                                  "FROM best_known")
        return {key: BestKnown(key, instance, dist, json.loads(routes), solver, found)
                for key, instance, dist, routes, solver, found in cursor}

    def add_route_picture(self, key: RunKey, picture: RoutePicture) -> None:
        """Store the route picture of run ``key`` (:mod:`mrtpp.store.pictures`) and commit at once."""
        write_picture(self._db, key, picture)
        self._db.commit()

    def route_picture(self, key: RunKey) -> RoutePicture | None:
        """The stored route picture of run ``key``, or ``None``."""
        return read_picture(self._db, key)

    def route_picture_keys(self) -> set[RunKey]:
        """The keys of the runs whose route picture is stored."""
        return stored_keys(self._db)

    def rows(self) -> list[RunRow]:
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


def _schema0_config_hash(config, entry) -> str:
    """The row key hash of schema 0: the map by its spec string, no penalty (read by :func:`upgrade_store`)."""
    return json_digest({
        "solver": entry.name, "settings": config.solver_settings(entry), "map": config.map,
        "planner": config.planner, "radius": config.robot_radius_m, "limit": config.time_limit_s,
        "max_tasks": config.max_tasks, "max_distance": config.max_distance_m,
        "discount": config.discount, "unit": config.distance_unit_m,
    })


def upgrade_store(results_dir: str | Path) -> tuple[int, int]:
    """Convert a store of schema 0 or 1 in place to :data:`SCHEMA_VERSION`; return (grids, rows re-keyed).

    From schema 0, every stored grid gets its identity, and the rows of its solvers the current
    ``config_hash`` (which names the map by content and includes the penalty). Rows of no stored grid keep
    their key and are simply never selected by a report. Converted rows carry no problem hash, so they are
    not offered as best-known solutions (``mrtpp best-known improve`` finds new ones for their instances).
    From schema 0 or 1, the store gets the empty table of the route pictures, which ``mrtpp store
    upgrade`` then fills (:func:`mrtpp.store.pictures.store_route_pictures`).

    Raises
    ------
    InputError
        No store, not a database, already current, or a grid whose map cannot be read any more.
    """
    from mrtpp.harness.config import config_from_dict

    path = Path(results_dir) / "runs.sqlite"
    if not path.exists():
        raise InputError(f"{path}: no store here")
    db, version, tables = _connect(path)
    with db:
        if version >= SCHEMA_VERSION or "grids" not in tables:
            raise InputError(f"{path}: already schema {max(version, SCHEMA_VERSION)}; nothing to convert")
        grids = list(db.execute("SELECT name, config FROM grids"))
        rekeyed = 0
        if version == 0:
            db.execute("ALTER TABLE grids ADD COLUMN identity TEXT NOT NULL DEFAULT ''")
            present = {record[1] for record in db.execute("PRAGMA table_info(runs)")}
            for name in sorted(set(COLUMNS) - present):
                db.execute(f"ALTER TABLE runs ADD COLUMN {name} {COLUMNS[name]}")
            db.execute(_BEST)
            for name, text in grids:
                config = config_from_dict(json.loads(text))
                for entry in config.solvers:
                    cursor = db.execute("UPDATE OR REPLACE runs SET config_hash = ? WHERE config_hash = ? AND "
                                        "solver = ?", (config.config_hash(entry), _schema0_config_hash(config, entry),
                                                       entry.label))
                    rekeyed += cursor.rowcount
                db.execute("UPDATE grids SET identity = ? WHERE name = ?", (config.identity(), name))
        db.execute(PICTURES_TABLE)
        db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
    db.close()
    return len(grids), rekeyed
