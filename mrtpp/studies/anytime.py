"""The ``anytime`` study: quality against time of the anytime solvers (``mrtpp/scenarios/anytime.toml``).

Its cells are every (instance, solver, budget, seed) solve of :func:`mrtpp.experiments.anytime.run_anytime`;
its records are in the results store (:mod:`mrtpp.store.records`).
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

from mrtpp.experiments.anytime import RECORD_KEYS, load_anytime, run_anytime, solve_records, solver_entries
from mrtpp.harness.executors import check_workers
from mrtpp.store.results import ResultsStore
from mrtpp.core.study import ReproduceOptions, StudyUi, check_solvers
from mrtpp.studies.common import study_store


class AnytimeStudy:
    kind = "anytime"
    options = frozenset({"solvers", "workers"})
    record_keys = RECORD_KEYS

    def __init__(self, path: Path, data: dict) -> None:
        self.path = path
        self.name = path.stem
        self.config = load_anytime(path)

    def cells(self):
        """``(instance, solver, budget_s, seed)`` of every solve, trial 0 of each instance."""
        return [(spec, entry.name, budget, seed) for spec in self.config.instances
                for entry, budget, seeds in solver_entries(self.config) for seed in seeds]

    def reproduce(self, options: ReproduceOptions, ui: StudyUi) -> int:
        check_workers(options.workers)
        config = self.config
        if options.solvers:
            check_solvers(options.solvers, config.anytime + config.beside, self.name)
            config = replace(config, anytime=tuple(n for n in config.anytime if n in options.solvers),
                             beside=tuple(n for n in config.beside if n in options.solvers))
        results_dir = options.folder(self.path.stem)

        def note(text: str) -> None:
            ui.note(f"[{time.strftime('%H:%M:%S')}] {text}")

        with study_store(self, options) as store:
            run_anytime(config, store.study_records(self.name, self.record_keys), workers=options.workers or 1,
                        cache_dir=results_dir / "cache", note=note)
            written = self.report(store, results_dir, ui)
        ui.say("wrote " + ", ".join(str(path) for path in written))
        return 0

    def report(self, store: ResultsStore, results_dir: Path, ui: StudyUi) -> list[Path]:
        """``anytime.csv``, ``anytime.md`` and ``anytime.png`` from the stored records."""
        from mrtpp.store.best_known import reference_lengths, registry_published, registry_with
        from mrtpp.report.anytime import write_anytime

        info = store.studies()[self.name]
        records = store.study_records(self.name)
        provenance = records.find(kind="provenance", study="anytime") or {}
        references = reference_lengths(registry_with({}), registry_published())
        return write_anytime(results_dir, solve_records(records, self.config), provenance, info.command, references)
