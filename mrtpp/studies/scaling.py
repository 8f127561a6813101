"""The ``scaling`` study: how far each method goes beyond T500R50 (``mrtpp/scenarios/scaling.toml``),
with the OVS-vs-exact comparison on Table I, resumable through ``results/scaling.jsonl``."""

from __future__ import annotations

import time
from pathlib import Path

from mrtpp.bench.executors import check_workers
from mrtpp.bench.scaling import Records, compare_on_table1, run_scaling, scaling_config, solve_records
from mrtpp.bench.study import ReproduceOptions, StudyUi


class ScalingStudy:
    kind = "scaling"

    def __init__(self, path: Path, data: dict) -> None:
        self.path = path
        self.config = scaling_config(path=path)

    def cells(self):
        """``(instance, solver)`` of every size and solver, trial 0 (a solver that fails stops at its size)."""
        return [(spec, entry.name) for group in self.config.groups for spec in group.instances
                for entry in self.config.solvers]

    def reproduce(self, options: ReproduceOptions, ui: StudyUi) -> int:
        from mrtpp.report.scaling import write_scaling

        check_workers(options.workers)
        config = scaling_config(options.time_limit_s, options.budget_s, path=self.path)
        workers = options.workers or 1
        results_dir = options.results_dir
        records = Records(results_dir / "scaling.jsonl")
        cache_dir = results_dir / "cache"
        command = options.command or f"mrtpp reproduce {self.path.stem}"
        ui.note(f"scaling: {', '.join(g for group in config.groups for g in group.instances)}; solvers "
                f"{', '.join(e.label for e in config.solvers)}; {config.time_limit_s:g} s limit, "
                f"{config.budget_s:g} s budget; matrices on {workers} worker(s)")

        def note(text: str) -> None:
            ui.note(f"[{time.strftime('%H:%M:%S')}] {text}")

        compare_on_table1(records, time_limit_s=config.time_limit_s, workers=workers, cache_dir=cache_dir, note=note)
        run_scaling(config, records, workers=workers, cache_dir=cache_dir, scheduler=options.scheduler, note=note)
        provenance = records.find(kind="provenance", study="scaling") or {}
        written = write_scaling(results_dir, records.items, solve_records(records, "scaling", config),
                                solve_records(records, "table1"), provenance, command)
        ui.say("wrote " + ", ".join(str(path) for path in written))
        return 0
