"""The ``paths`` study: Fig. 3, every path planner on the same seeded pairs of each map
(``mrtpp/scenarios/paths.toml``); its cells are (map, planner), its records in the results store."""

from __future__ import annotations

from pathlib import Path

from mrtpp.experiments.paths import (RECORD_KEYS, load_paths_config, run_paths_experiment, stored_raw,
                                    summarise_paths)
from mrtpp.report.paths import paths_markdown
from mrtpp.store.results import ResultsStore
from mrtpp.core.study import ReproduceOptions, StudyUi
from mrtpp.core.errors import InputError
from mrtpp.studies.common import study_store


def map_overrides(maps) -> dict[str, str]:
    """``--map ENV=FILE`` options as ``{env: map spec}`` (a built-in map's name is a map too)."""
    overrides = {}
    for item in maps:
        env, sep, spec = item.partition("=")
        if not sep or not env or not spec:
            raise InputError(f"--map '{item}': expected ENV=FILE, e.g. large=path/to/map.json")
        overrides[env] = spec
    return overrides


class PathsStudy:
    kind = "paths"
    options = frozenset({"queries", "maps"})
    record_keys = RECORD_KEYS

    def __init__(self, path: Path, data: dict) -> None:
        self.path = path
        self.name = path.stem

    def cells(self):
        """``(env, planner)`` of every map and planner."""
        config = load_paths_config(self.path)
        return [(entry.env, name) for entry in config.maps for name in config.planners]

    def reproduce(self, options: ReproduceOptions, ui: StudyUi) -> int:
        """Exit code 1 if a returned path collided."""
        from mrtpp.report.paths import write_paths_report

        if options.queries is not None and options.queries < 1:
            raise InputError(f"--queries {options.queries}: needs at least one start/goal pair")
        config = load_paths_config(self.path, map_overrides=map_overrides(options.maps))
        results_dir = options.folder(self.path.stem)
        with ui.progress() as bar:
            tasks = {}

            def progress(label, done, total):
                if label not in tasks:
                    tasks[label] = bar.add_task(label, total=total)
                bar.update(tasks[label], completed=done, total=total)

            with study_store(self, options) as store:
                table = run_paths_experiment(config, results_dir, tests=options.queries, progress=progress,
                                             records=store.study_records(self.name, self.record_keys))
        write_paths_report(table, results_dir, config)
        ui.say(paths_markdown(table))
        ui.say(f"wrote {results_dir / 'paths.csv'}, {results_dir / 'paths.md'}, {results_dir / 'paths.png'}")
        if int(table["collisions"].sum()) > 0:
            ui.note("some returned paths collide (see the collisions column)")
            return 1
        return 0

    def report(self, store: ResultsStore, results_dir: Path, ui: StudyUi) -> list[Path]:
        """``paths.csv``, ``paths.md``, ``paths.png`` and the paper comparison from the stored raw tables."""
        from mrtpp.report.paths import write_paths_report

        config = load_paths_config(self.path)
        table = summarise_paths(stored_raw(config, store.study_records(self.name)), config.penalty_m)
        return write_paths_report(table, results_dir, config)
