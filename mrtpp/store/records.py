"""The records of the studies that are not grids (scaling, anytime, paths, a kind of your own), in the results store.

Every study keeps its records in the ``records`` table of ``<results>/runs.sqlite``, beside the grids'
runs: one row per record with a typed key (the study, the record's ``kind`` and the fields the study
declares for that kind, :attr:`mrtpp.core.study.Study.record_keys`) and the record itself as a JSON
payload. A record is committed as soon as it exists, so a study stopped at any point resumes with nothing
lost; a record of a key already stored replaces it. The ``studies`` table remembers each study's kind,
scenario file and provenance (the command that ran it and any notes on how the run went), so ``mrtpp
report`` rebuilds its tables from the store alone.

:func:`import_jsonl` and :func:`import_paths_folder` convert the files earlier versions of mrtpp kept
(``scaling.jsonl``, ``anytime.jsonl``, the per-map files of ``paths/``); ``mrtpp store upgrade`` calls them.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

from mrtpp.core.errors import InputError

RecordKeys = Mapping[str, tuple[str, ...]]
"""For each record ``kind``, the fields that identify a record of it (a missing field counts as ``None``)."""

RECORDS_TABLE = ("CREATE TABLE IF NOT EXISTS records (study TEXT NOT NULL, kind TEXT NOT NULL, key TEXT NOT NULL, "
                 "payload TEXT NOT NULL, finished_at TEXT, PRIMARY KEY (study, kind, key))")
STUDIES_TABLE = ("CREATE TABLE IF NOT EXISTS studies (name TEXT PRIMARY KEY, kind TEXT NOT NULL, "
                 "scenario TEXT NOT NULL, provenance TEXT NOT NULL)")


def record_key(record: dict, keys: RecordKeys) -> str:
    """The canonical key of ``record``: the fields ``keys`` declares for its kind, as JSON.

    Raises
    ------
    ValueError
        ``keys`` declares no fields for the record's kind.
    """
    kind = record.get("kind")
    if kind not in keys:
        raise ValueError(f"record of unknown kind {kind!r}: {sorted(record)}")
    return json.dumps([record.get(name) for name in keys[kind]])


@dataclass(frozen=True)
class StudyInfo:
    """What the store remembers of one study: its kind, its scenario and its provenance."""

    name: str
    kind: str
    scenario: str
    command: str | None = None
    notes: tuple[str, ...] = field(default=())


class StudyRecords:
    """One study's records, read in the order they were first written; each :meth:`add` is committed.

    Parameters
    ----------
    db : the store's open connection (:meth:`mrtpp.store.results.ResultsStore.study_records`).
    study : the study's name (its scenario file's stem, e.g. ``scaling``).
    keys : the study's record keys (:attr:`mrtpp.core.study.Study.record_keys`); only records of its kinds
        can be added (none without it: the records are read only).
    commit : commit after every record (``False`` inside a conversion's one transaction).
    """

    def __init__(self, db, study: str, keys: RecordKeys | None = None, commit: bool = True) -> None:
        self._db = db
        self.study = study
        self.keys: RecordKeys = keys or {}
        self._commit = commit
        cursor = db.execute("SELECT payload FROM records WHERE study = ? ORDER BY rowid", (study,))
        self.items: list[dict] = [json.loads(payload) for (payload,) in cursor]

    def find(self, **fields) -> dict | None:
        """The first record whose ``fields`` all have the given values, or ``None``."""
        for item in self.items:
            if all(item.get(name) == value for name, value in fields.items()):
                return item
        return None

    def add(self, record: dict) -> dict:
        """Store ``record`` (replacing one of the same key) and commit; return it."""
        key = record_key(record, self.keys)
        self._db.execute("INSERT OR REPLACE INTO records (study, kind, key, payload, finished_at) VALUES (?, ?, ?, ?, ?)",
                         (self.study, record["kind"], key, json.dumps(record, default=float),
                          record.get("finished_at")))
        if self._commit:
            self._db.commit()
        self.items = [item for item in self.items
                      if item.get("kind") != record["kind"] or record_key(item, self.keys) != key]
        self.items.append(record)
        return record


def remember_study(db, info: StudyInfo, commit: bool = True) -> None:
    """Store (or replace) what the store knows of study ``info.name``."""
    provenance = json.dumps({"command": info.command, "notes": list(info.notes)})
    db.execute("INSERT OR REPLACE INTO studies (name, kind, scenario, provenance) VALUES (?, ?, ?, ?)",
               (info.name, info.kind, info.scenario, provenance))
    if commit:
        db.commit()


def stored_studies(db) -> dict[str, StudyInfo]:
    """Every study the store holds records of, by name."""
    out = {}
    for name, kind, scenario, text in db.execute("SELECT name, kind, scenario, provenance FROM studies ORDER BY name"):
        provenance = json.loads(text)
        out[name] = StudyInfo(name, kind, scenario, provenance.get("command"), tuple(provenance.get("notes") or ()))
    return out


def study_info(db, name: str) -> StudyInfo | None:
    """The stored :class:`StudyInfo` of ``name``, or ``None``."""
    return stored_studies(db).get(name)


_COMMAND = re.compile(r"^Command: `([^`]+)`")
_NOTE = "How this run went:"


def report_provenance(markdown: Path) -> tuple[str | None, tuple[str, ...]]:
    """The command and the run notes an earlier report ``markdown`` names (kept when its records are converted)."""
    if not markdown.exists():
        return None, ()
    command, notes = None, []
    for line in markdown.read_text().splitlines():
        match = _COMMAND.match(line)
        if match and command is None:
            command = match.group(1)
        elif line.startswith(_NOTE):
            notes.append(line)
    return command, tuple(notes)


def import_jsonl(db, path: Path, study: str, keys: RecordKeys) -> int:
    """Copy every record of the JSON-lines file ``path`` into the store as study ``study``, whose records
    have ``keys``; the count.

    Raises
    ------
    InputError
        A line is not a JSON record of a kind ``keys`` declares.
    """
    records = StudyRecords(db, study, keys, commit=False)
    count = 0
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
            record_key(record, keys)
        except (ValueError, TypeError, AttributeError) as err:
            raise InputError(f"{path}: line {number} is not a study record ({err})") from None
        records.add(record)
        count += 1
    return count


def import_paths_folder(db, folder: Path, keys: RecordKeys, study: str = "paths") -> tuple[int, list[Path]]:
    """Copy the per-map files of an earlier paths study (``<env>.json``, ``<env>-cases.json``,
    ``<env>-<planner>.csv``) into the store as ``pairs`` and ``queries`` records (of the paths study's
    ``keys``); the number of records and the files copied (the cases files excepted)."""
    import pandas as pd

    from mrtpp.core.files import output_path

    records = StudyRecords(db, study, keys, commit=False)
    count, copied = 0, []
    for meta_path in sorted(folder.glob("*.json")):
        if meta_path.name.endswith("-cases.json"):
            continue
        meta = json.loads(meta_path.read_text())
        if "pairs" not in meta:
            continue
        env = meta.get("env") or meta_path.stem
        cases_path = output_path(folder, env, "-cases.json")
        if not cases_path.exists():
            raise InputError(f"{meta_path}: its cases file {cases_path.name} is missing")
        records.add({"kind": "pairs", "env": env, "pairs_hash": meta["pairs"],
                     "cases": json.loads(cases_path.read_text())})
        count += 1
        copied.append(meta_path)
        for planner, planner_hash in meta.get("planners", {}).items():
            raw_path = output_path(folder, f"{env}-{planner}", ".csv")
            if not raw_path.exists():
                continue
            table = pd.read_csv(raw_path)
            records.add({"kind": "queries", "env": env, "planner": planner, "planner_hash": planner_hash,
                         "columns": {column: table[column].tolist() for column in table.columns}})
            count += 1
            copied.append(raw_path)
    return count, copied
