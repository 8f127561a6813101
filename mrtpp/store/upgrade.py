"""``mrtpp store upgrade``: bring a results folder written by an earlier mrtpp into the one store.

Four conversions, each done when there is something to convert, all in place:

* a ``runs.sqlite`` of schema 0 gets the grid identities and current run keys, and one of schema 0 or 1
  the table of the route pictures (:func:`mrtpp.store.results.upgrade_store`);
* every stored grid whose route picture has no data in the store (a store written before that table)
  gets it: the pictured run's instance drawn again and its legs planned
  (:func:`mrtpp.store.pictures.store_route_pictures`), so that ``mrtpp report`` draws the picture
  without planning;
* every ``<study>.jsonl`` (the scaling and anytime studies kept their records in JSON lines) becomes
  that study's records (:func:`mrtpp.store.records.import_jsonl`), with the command and run notes of
  the ``<study>.md`` report beside it as the study's provenance; the JSON-lines file is then removed;
* a ``paths/`` folder of per-map files (``<env>.json``, ``<env>-<planner>.csv``) becomes the paths
  study's records (:func:`mrtpp.store.records.import_paths_folder`); those files are then removed
  (the ``<env>-cases.json`` exports stay).

Each conversion is one transaction: an error leaves the store and the files as they were (the route
pictures are stored one by one: those planned before an error stay, and the next upgrade plans the rest).
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

from mrtpp.harness.config import BenchConfig, config_from_dict
from mrtpp.store.pictures import missing_pictures, store_route_pictures
from mrtpp.store.records import StudyInfo, import_jsonl, import_paths_folder, report_provenance
from mrtpp.store.results import SCHEMA_VERSION, CoordinatorLock, ResultsStore, upgrade_store
from mrtpp.core.errors import InputError
from mrtpp.core.study import record_keys, scenario_reference


def _schema(path: Path) -> int | None:
    if not path.exists():
        return None
    with sqlite3.connect(path) as db:
        return db.execute("PRAGMA user_version").fetchone()[0]


def _pictureless_grids(results_dir: Path) -> list[BenchConfig]:
    """The stored grids of ``results_dir`` whose pictured run has no stored route picture."""
    with ResultsStore(results_dir) as store:
        configs = [config_from_dict(data) for _, data in sorted(store.grids().items())]
        return [config for config, _ in missing_pictures(configs, store.rows(), store.route_picture_keys())]


def _study(name: str, source: Path):
    """The study of scenario ``name``, whose records a file of an earlier mrtpp holds."""
    from mrtpp.core.study import load_study

    try:
        return load_study(name)
    except InputError:
        raise InputError(f"{source}: no scenario '{name}' to file its records under (rename the file after "
                         "its study's scenario)") from None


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
        lines.append(f"{store_path}: converted schema {version} to {SCHEMA_VERSION}, {grids} grid(s), {rekeyed} "
                     "runs re-keyed")
    pictureless = _pictureless_grids(results_dir) if version is not None else []
    journals = sorted(results_dir.glob("*.jsonl"))
    paths_folder = results_dir / "paths"
    metas = [p for p in sorted(paths_folder.glob("*.json")) if not p.name.endswith("-cases.json")
             and "pairs" in json.loads(p.read_text())] if paths_folder.is_dir() else []
    if not lines and not pictureless and not journals and not metas:
        raise InputError(f"{results_dir}: nothing to convert (the store is current and there are no study files "
                         "of an earlier mrtpp)")
    with CoordinatorLock(results_dir), ResultsStore(results_dir) as store:
        if pictureless:
            count = store_route_pictures(store, pictureless)
            lines.append(f"{store_path}: {count} route picture(s) planned and stored")
        for journal in journals:
            name = journal.stem
            study = _study(name, journal)
            command, notes = report_provenance(results_dir / f"{name}.md")
            with store.transaction() as db:
                count = import_jsonl(db, journal, name, record_keys(study))
                store.remember_study(StudyInfo(name, study.kind, scenario_reference(study.path),
                                               command or f"mrtpp reproduce {name}", notes), commit=False)
            journal.unlink()
            lines.append(f"{journal}: {count} records -> {store_path} (study {name}); file removed")
        if metas:
            study = _study("paths", paths_folder)
            with store.transaction() as db:
                count, copied = import_paths_folder(db, paths_folder, record_keys(study))
                store.remember_study(StudyInfo("paths", study.kind, scenario_reference(study.path),
                                               "mrtpp reproduce paths"), commit=False)
            for path in copied:
                path.unlink()
            lines.append(f"{paths_folder}: {count} records -> {store_path} (study paths); per-map tables removed")
    return lines
