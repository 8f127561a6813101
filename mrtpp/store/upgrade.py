"""``mrtpp store upgrade``: bring a results folder written by an earlier mrtpp into the one store.

Three conversions, each done when there is something to convert, all in place:

* a ``runs.sqlite`` of schema 0 gets the grid identities and current run keys
  (:func:`mrtpp.store.results.upgrade_store`);
* every ``<study>.jsonl`` (the scaling and anytime studies kept their records in JSON lines) becomes
  that study's records (:func:`mrtpp.store.records.import_jsonl`), with the command and run notes of
  the ``<study>.md`` report beside it as the study's provenance; the JSON-lines file is then removed;
* a ``paths/`` folder of per-map files (``<env>.json``, ``<env>-<planner>.csv``) becomes the paths
  study's records (:func:`mrtpp.store.records.import_paths_folder`); those files are then removed
  (the ``<env>-cases.json`` exports stay).

Each conversion is one transaction: an error leaves the store and the files as they were.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

from mrtpp.store.records import StudyInfo, import_jsonl, import_paths_folder, report_provenance
from mrtpp.store.results import SCHEMA_VERSION, CoordinatorLock, ResultsStore, upgrade_store
from mrtpp.core.errors import InputError


def _schema(path: Path) -> int | None:
    if not path.exists():
        return None
    with sqlite3.connect(path) as db:
        return db.execute("PRAGMA user_version").fetchone()[0]


def _study_kind(name: str, source: Path) -> tuple[str, str]:
    from mrtpp.core.study import load_study, scenario_reference

    try:
        study = load_study(name)
    except InputError:
        raise InputError(f"{source}: no scenario '{name}' to file its records under (rename the file after "
                         "its study's scenario)") from None
    return study.kind, scenario_reference(study.path)


def upgrade_folder(results_dir: str | Path) -> list[str]:
    """Every conversion of the module docstring that ``results_dir`` needs; one line per conversion done.

    Raises
    ------
    InputError
        Nothing to convert, or a file that cannot be converted (which file, what is wrong).
    """
    results_dir = Path(results_dir)
    lines = []
    store_path = results_dir / "runs.sqlite"
    version = _schema(store_path)
    if version is not None and version < SCHEMA_VERSION:
        grids, rekeyed = upgrade_store(results_dir)
        lines.append(f"{store_path}: converted {grids} grid(s), {rekeyed} runs re-keyed")
    journals = sorted(results_dir.glob("*.jsonl"))
    paths_folder = results_dir / "paths"
    metas = [p for p in sorted(paths_folder.glob("*.json")) if not p.name.endswith("-cases.json")
             and "pairs" in json.loads(p.read_text())] if paths_folder.is_dir() else []
    if not lines and not journals and not metas:
        raise InputError(f"{results_dir}: nothing to convert (the store is current and there are no study files "
                         "of an earlier mrtpp)")
    with CoordinatorLock(results_dir), ResultsStore(results_dir) as store:
        for journal in journals:
            name = journal.stem
            kind, scenario = _study_kind(name, journal)
            command, notes = report_provenance(results_dir / f"{name}.md")
            with store.transaction() as db:
                count = import_jsonl(db, journal, name)
                store.remember_study(StudyInfo(name, kind, scenario, command or f"mrtpp reproduce {name}", notes),
                                     commit=False)
            journal.unlink()
            lines.append(f"{journal}: {count} records -> {store_path} (study {name}); file removed")
        if metas:
            kind, scenario = _study_kind("paths", paths_folder)
            with store.transaction() as db:
                count, copied = import_paths_folder(db, paths_folder)
                store.remember_study(StudyInfo("paths", kind, scenario, "mrtpp reproduce paths"), commit=False)
            for path in copied:
                path.unlink()
            lines.append(f"{paths_folder}: {count} records -> {store_path} (study paths); per-map tables removed")
    return lines
