"""The ``scaling`` study: how far each method goes beyond T500R50 (``mrtpp/scenarios/scaling.toml``),
with the OVS-vs-exact comparison on Table I; its records are in the results store (:mod:`mrtpp.store.records`)."""

from __future__ import annotations

import os
import time
from dataclasses import replace
from pathlib import Path

from mrtpp.harness.executors import check_workers
from mrtpp.experiments.scaling import RECORD_KEYS, compare_on_table1, run_scaling, scaling_config, solve_records
from mrtpp.store.results import ResultsStore
from mrtpp.core.study import ReproduceOptions, StudyUi, check_solvers
from mrtpp.studies.common import study_store


class ScalingStudy:
    kind = "scaling"
    options = frozenset({"time_limit_s", "budget_s", "solvers", "matrix_workers", "scheduler"})
    record_keys = RECORD_KEYS

    def __init__(self, path: Path, data: dict) -> None:
        self.path = path
        self.name = path.stem
        self.config = scaling_config(path=path)

    def cells(self):
        """``(instance, solver)`` of every size and solver, trial 0 (a solver that fails stops at its size)."""
        return [(spec, entry.name) for group in self.config.groups for spec in group.names()
                for entry in self.config.solvers]

    def reproduce(self, options: ReproduceOptions, ui: StudyUi) -> int:
        check_workers(options.matrix_workers, "--matrix-workers")
        config = scaling_config(options.time_limit_s, options.budget_s, path=self.path)
        if options.solvers:
            check_solvers(options.solvers, [key for e in config.solvers for key in (e.label, e.name)], self.name)
            config = replace(config, solvers=tuple(e for e in config.solvers
                                                   if e.label in options.solvers or e.name in options.solvers))
        workers = options.matrix_workers or os.cpu_count() or 1
        results_dir = options.folder(self.path.stem)
        cache_dir = results_dir / "cache"
        ui.note(f"scaling: {', '.join(g for group in config.groups for g in group.names())}; solvers "
                f"{', '.join(e.label for e in config.solvers)}; {config.time_limit_s:g} s limit, "
                f"{config.budget_s:g} s budget; matrices on {workers} worker(s)")

        def note(text: str) -> None:
            ui.note(f"[{time.strftime('%H:%M:%S')}] {text}")

        with study_store(self, options) as store:
            records = store.study_records(self.name, self.record_keys)
            compare_on_table1(records, time_limit_s=config.time_limit_s, workers=workers, cache_dir=cache_dir,
                              note=note)
            run_scaling(config, records, workers=workers, cache_dir=cache_dir, scheduler=options.scheduler, note=note)
            written = self.report(store, results_dir, ui, config)
        ui.say("wrote " + ", ".join(str(path) for path in written))
        return 0

    def report(self, store: ResultsStore, results_dir: Path, ui: StudyUi, config=None) -> list[Path]:
        """``scaling.csv/.md/.png`` and ``matrices-ovs-vs-exact.csv/.md`` from the stored records of
        ``config`` (default: the scenario's settings)."""
        from mrtpp.report.scaling import write_scaling

        info = store.studies()[self.name]
        records = store.study_records(self.name)
        provenance = records.find(kind="provenance", study="scaling") or {}
        solves = solve_records(records, "scaling", config or self.config)
        return write_scaling(results_dir, records.items, solves, solve_records(records, "table1"), provenance,
                             info.command, info.notes)
