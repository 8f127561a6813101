"""The ``anytime`` study: quality against time of the anytime baselines (``mrtpp/scenarios/anytime.toml``).

Its cells are every (instance, solver, budget, seed) solve of :func:`mrtpp.bench.anytime.run_anytime`,
resumable through ``results/anytime.jsonl``.
"""

from __future__ import annotations

import time
from pathlib import Path

from mrtpp.bench.anytime import load_anytime, run_anytime, solve_records, solver_entries
from mrtpp.bench.executors import check_workers
from mrtpp.bench.scaling import Records
from mrtpp.bench.study import ReproduceOptions, StudyUi


class AnytimeStudy:
    kind = "anytime"

    def __init__(self, path: Path, data: dict) -> None:
        self.path = path
        self.config = load_anytime(path)

    def cells(self):
        """``(instance, solver, budget_s, seed)`` of every solve, trial 0 of each instance."""
        return [(spec, entry.name, budget, seed) for spec in self.config.instances
                for entry, budget, seeds in solver_entries(self.config) for seed in seeds]

    def reproduce(self, options: ReproduceOptions, ui: StudyUi) -> int:
        from mrtpp.report.anytime import write_anytime

        check_workers(options.workers)
        results_dir = options.results_dir
        records = Records(results_dir / "anytime.jsonl")
        command = options.command or f"mrtpp reproduce {self.path.stem}"

        def note(text: str) -> None:
            ui.note(f"[{time.strftime('%H:%M:%S')}] {text}")

        run_anytime(self.config, records, workers=options.workers or 1, cache_dir=results_dir / "cache", note=note)
        provenance = records.find(kind="provenance", study="anytime") or {}
        written = write_anytime(results_dir, solve_records(records, self.config), provenance, command)
        ui.say("wrote " + ", ".join(str(path) for path in written))
        return 0
