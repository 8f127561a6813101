"""The study kinds (:data:`mrtpp.core.registry.STUDY_KINDS`): each runs its experiment through ``experiments/`` and
writes its report through ``report/``, talking to the user only through a
:class:`mrtpp.core.study.StudyUi`."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

from mrtpp.store.records import StudyInfo
from mrtpp.store.results import CoordinatorLock, ResultsStore
from mrtpp.core.study import ReproduceOptions, StudyUi, load_study, scenario_reference


@contextmanager
def study_store(study, options: ReproduceOptions):
    """The locked, open store of ``study``'s results folder, the study remembered in it (its kind,
    scenario and command; notes on an earlier run kept), for a study that is not a grid."""
    results_dir = options.folder(study.name)
    with CoordinatorLock(results_dir), ResultsStore(results_dir) as store:
        known = store.studies().get(study.name)
        store.remember_study(StudyInfo(study.name, study.kind, scenario_reference(study.path),
                                       options.command or f"mrtpp reproduce {study.name}",
                                       known.notes if known else ()))
        yield store


def rebuild_studies(store: ResultsStore, results_dir: str | Path, ui: StudyUi) -> list[str]:
    """``mrtpp report`` for the studies that are not grids: each stored study's tables rebuilt from
    ``store`` by its own :meth:`~mrtpp.core.study.Study.report`; one line per study."""
    lines = []
    for name, info in store.studies().items():
        study = load_study(info.scenario)
        written = study.report(store, Path(results_dir), ui)
        count = len(store.study_records(name).items)
        lines.append(f"{name} ({info.kind}): {count} records -> " + ", ".join(str(path) for path in written))
    return lines
