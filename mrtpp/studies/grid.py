"""The ``grid`` study: a benchmark grid (Table I, smoke, ``mrtpp bench``, a scenario file of your own).

Its cells are every (instance, trial, solver) of the grid; a run is stored in ``runs.sqlite`` and the
grid's report is rebuilt from the store (``experiments/grid.py``, ``report/build.py``).
"""

from __future__ import annotations

from pathlib import Path

from mrtpp.harness.config import BenchConfig, load_config, validate_grid, with_overrides
from mrtpp.harness.executors import TIMING_WORKERS, check_workers, make_executor
from mrtpp.core.study import ReproduceOptions, StudyUi, check_solvers


def executor_for(ui: StudyUi, workers: int | None, scheduler: str | None, timing: bool = True):
    """:func:`mrtpp.harness.executors.make_executor`, its note (more than one timed solve at a time) shown."""
    executor, cores, note = make_executor(workers, scheduler, timing)
    if note:
        ui.note(note)
    return executor, cores


def run_grid_study(config: BenchConfig, defaults: BenchConfig, results_dir: Path, ui: StudyUi,
                   workers: int | None, scheduler: str | None, retry_failed: bool = False,
                   retry_shared: bool = False, best_known_file: Path | None = None,
                   matrix_workers: int | None = None) -> int:
    """Run a grid with progress bars, store rows, rebuild its report, show the end table and summary.

    ``workers`` solves run at a time (``None``: one), the cost matrices are built by ``matrix_workers``
    processes (``None``: every core). Everything is validated before the store is opened, so a command
    that ends with exit 2 writes nothing; the grid is stored under :func:`mrtpp.harness.config.grid_name`
    (its own tables when its settings differ from the scenario file ``defaults``). Returns the exit
    code: 130 when interrupted, 1 when a solve crashed, else 0.
    """
    from mrtpp.harness.config import config_from_dict
    from mrtpp.store.published import grid_published
    from mrtpp.experiments.grid import claimed_grid, run_grid, termination_as_interrupt
    from mrtpp.store.best_known import offer_to_registry, registry_path
    from mrtpp.report.summary import finish_grid

    validate_grid(config)
    check_workers(matrix_workers, "--matrix-workers")
    published = grid_published(config)
    if published:
        offer_to_registry({}, best_known_file, published)
        ui.note(f"{len(published)} published value(s) offered to {registry_path(best_known_file)}")
    executor, cores = executor_for(ui, workers, scheduler)
    with claimed_grid(config, defaults, results_dir) as (name, store):
        if name != config.name:
            ui.note(f"grid '{name}': settings differ from the scenario's defaults, so it has tables of its own")
        with ui.progress() as bar:
            matrix_task = bar.add_task("cost matrices", total=None)
            run_task = bar.add_task("solves", total=None, visible=False)

            def on_matrix(spec, trial, done, total):
                bar.update(matrix_task, description=f"{config.planner} matrices {spec} trial {trial}",
                           completed=done, total=total)

            def on_start(count):
                bar.update(matrix_task, visible=False)
                bar.update(run_task, total=count, visible=True)

            def on_row(row):
                bar.update(run_task, advance=1, description=f"{row['instance']} t{row['trial']} {row['solver']}: "
                                                              f"{row['status']}")

            try:
                with termination_as_interrupt():
                    run = run_grid(config, results_dir, executor, workers=matrix_workers or cores,
                                   redo_failed=retry_failed,
                                   redo_shared=retry_shared, store=store, on_matrix=on_matrix, on_start=on_start,
                                   on_row=on_row)
            except KeyboardInterrupt:
                ui.note("interrupted: every finished run is stored; run the same command again to resume")
                return 130
        grid = config_from_dict(store.grids()[name])  # the whole grid, not only this run's solvers
        written, summary, known = finish_grid(name, grid, store, results_dir, best_known_file)
        ui.table(summary.title, summary.columns, summary.rows, no_wrap=True)
        ui.say(f"runs: {run.runs} new, {run.skipped} already stored")
        ui.say(summary.totals_line())
        ui.say(f"wall time: {run.wall_time_s:.1f} s; wrote " + ", ".join(str(p) for p in written))
        ui.say(f"best-known solutions: {len(known)} in {registry_path(best_known_file)}")
        return 1 if summary.crashes else 0


class GridStudy:
    """A benchmark grid read from its scenario file."""

    kind = "grid"
    options = frozenset({"trials", "time_limit_s", "budget_s", "solvers", "workers", "matrix_workers", "scheduler",
                         "retry_failed", "retry_shared", "best_known_file"})

    def __init__(self, path: Path, data: dict) -> None:
        self.path = path
        self.defaults = load_config(path)

    def cells(self):
        """Every (group, instance, trial, solver) cell of the grid as the scenario declares it."""
        return self.defaults.cells()

    def reproduce(self, options: ReproduceOptions, ui: StudyUi) -> int:
        from mrtpp.harness.estimate import estimate_seconds
        from mrtpp.store.results import FAILED_STATUSES, ResultsStore

        config, note = with_overrides(self.defaults, trials=options.trials, time_limit_s=options.time_limit_s,
                                      budget_s=options.budget_s, solvers=self.solvers(options.solvers))
        if note:
            ui.note(note)
        validate_grid(config)
        check_workers(options.workers)
        check_workers(options.matrix_workers, "--matrix-workers")
        rows = []
        results_dir = options.folder(self.path.stem)
        if (results_dir / "runs.sqlite").exists():
            with ResultsStore(results_dir) as store:
                rows = store.rows()
        likely_s, worst_s, pending = estimate_seconds(config, rows, lambda row: (
            options.retry_failed and row["status"] in FAILED_STATUSES) or (
            options.retry_shared and (row["concurrent_solves"] or 1) > 1))
        workers = options.workers
        where = "the cluster's workers" if options.scheduler else f"{workers or TIMING_WORKERS} local worker(s)"
        parallel = 1 if options.scheduler else (workers or TIMING_WORKERS)
        ui.note(f"{config.name}: {pending} runs to do; estimated {likely_s / parallel / 3600:.1f} h of solving "
                f"(worst case, every run to its {config.time_limit_s:g} s limit: {worst_s / parallel / 3600:.1f} h)"
                f" on {where}, plus cost-matrix building")
        return run_grid_study(config, self.defaults, results_dir, ui, workers, options.scheduler,
                              options.retry_failed, options.retry_shared, options.best_known_file,
                              matrix_workers=options.matrix_workers)

    def solvers(self, names: tuple[str, ...]):
        """The scenario's ``[[solvers]]`` entries that ``--solvers`` names (by label or name), in the
        scenario's order; ``None`` (keep them all) when it names none."""
        if not names:
            return None
        entries = self.defaults.solvers
        check_solvers(names, [key for entry in entries for key in (entry.label, entry.name)], self.path.stem)
        return tuple(entry for entry in entries if entry.label in names or entry.name in names)

    def report(self, store, results_dir: Path, ui: StudyUi) -> list[Path]:
        """Every grid of the store rebuilt with the registry's best-knowns and published values (as
        ``mrtpp report`` does for each stored grid)."""
        from mrtpp.store.best_known import offer_to_registry, registry_published
        from mrtpp.report.build import build_report
        from mrtpp.harness.config import config_from_dict

        known, published = offer_to_registry(store.best_known()), registry_published()
        rows = store.rows()
        written = []
        for name, data in sorted(store.grids().items()):
            written += build_report(name, config_from_dict(data), rows, results_dir, best_known=known,
                                    published=published)
        return written
