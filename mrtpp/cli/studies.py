"""Experiments: ``mrtpp bench`` (one spec), ``mrtpp reproduce`` (a study), ``mrtpp report`` (tables from the
store), ``mrtpp store upgrade``."""

from __future__ import annotations

import sys
from functools import lru_cache
from pathlib import Path
from typing import Callable, Optional

import typer

from mrtpp.core.study import read_scenario
from mrtpp.cli.app import app, store_app
from mrtpp.cli.plain import DeferredDefault
from mrtpp.cli.ui import BK_DEFAULT, BK_HELP, CliUi, console, csv_list, exit_with, out


@lru_cache(maxsize=1)
def bench_scenario() -> dict:
    """mrtpp/scenarios/bench.toml, whose settings mrtpp bench --help shows as its defaults (read once, when
    the command is built)."""
    return read_scenario("bench")[1]


def bench_default(text: Callable[[dict], str]) -> DeferredDefault:
    """The default ``text`` tells of bench.toml's settings, worked out when the command is built."""
    return DeferredDefault(lambda: text(bench_scenario()))


@app.command()
def bench(
    spec: str = typer.Argument(..., metavar="SPEC", help="Instance spec such as T200R50."),
    trials: Optional[int] = typer.Option(None, "--trials", show_default=bench_default(lambda b: str(b["trials"])),
                                         help="Trials (instance draws)."),
    solvers: Optional[str] = typer.Option(
        None, "--solvers", metavar="NAMES", show_default=bench_default(
            lambda b: ", ".join(s["name"] for s in b["solvers"])), help="Comma-separated solver names, or 'all'."),
    map_spec: Optional[str] = typer.Option(None, "--map", metavar="NAME|FILE",
                                           show_default=bench_default(lambda b: b["map"]),
                                           help="Built-in map name or map file."),
    planner: Optional[str] = typer.Option(None, "--planner", show_default=bench_default(lambda b: b["planner"]),
                                          help="Planner for the cost matrices."),
    time_limit_s: Optional[float] = typer.Option(None, "--time-limit",
                                                 show_default=bench_default(lambda b: f"{b['time_limit_s']:g}"),
                                                 help="Failure limit per solve (s)."),
    budget_s: Optional[float] = typer.Option(
        None, "--budget", show_default=bench_default(lambda b: f"{b['budget_s']:g}, fitted under a shorter "
                                                     "--time-limit"), help="Search budget of the anytime solvers (s)."),
    max_tasks: Optional[int] = typer.Option(None, "--max-tasks",
                                            show_default=bench_default(lambda b: str(b["max_tasks"])),
                                            help="Tasks per robot (L_max)."),
    max_distance_m: Optional[float] = typer.Option(None, "--max-distance",
                                                   show_default=bench_default(lambda b: f"{b['max_distance_m']:g}"),
                                                   help="Route length per robot (D_max, m)."),
    robot_radius_m: Optional[float] = typer.Option(None, "--robot-radius",
                                                   show_default=bench_default(lambda b: f"{b['robot_radius_m']:g}"),
                                                   help="Robot radius of the draws and the paths (m)."),
    workers: Optional[int] = typer.Option(None, "--workers", show_default="1", help="Solves at a time (1: honest "
                                          "timings; more share the cores and inflate the stored times)."),
    matrix_workers: Optional[int] = typer.Option(None, "--matrix-workers", show_default="all cores",
                                                 help="Processes building the cost matrices."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", metavar="ADDRESS", show_default="local processes",
                                            help="Dask scheduler address tcp://host:8786: solves and matrices on "
                                            "its workers."),
    results_dir: Path = typer.Option(Path("results"), "--results", metavar="DIR",
                                     help="Results folder (store, tables, plots)."),
    retry_failed: bool = typer.Option(False, "--retry-failed", help="Run the grid's stored timeouts and crashes "
                                      "again, replacing their rows (infeasible results are answers and stay)."),
    retry_shared: bool = typer.Option(False, "--retry-shared", help="Run again, one at a time, the grid's stored runs "
                                      "that ran beside another solve (inflated times), replacing their rows."),
    best_known_file: Optional[Path] = typer.Option(None, "--best-known", show_default=BK_DEFAULT, help=BK_HELP),
) -> None:
    """Benchmark one instance spec; defaults from mrtpp/scenarios/bench.toml.

    Other settings than the defaults (map, planner, limits, budget, robot radius) make a grid of their own
    in the same results folder, named after what differs (bench-T200R50-medium-limit60s); trials and
    solvers extend the grid.
    """
    from mrtpp.harness.config import bench_grid

    config, defaults, note = bench_grid(spec, trials=trials, solvers=solvers, map=map_spec, planner=planner,
                                        time_limit_s=time_limit_s, budget_s=budget_s, max_tasks=max_tasks,
                                        max_distance_m=max_distance_m, robot_radius_m=robot_radius_m)
    if note:
        console.print(note)
    from mrtpp.studies.grid import run_grid_study

    exit_with(run_grid_study(config, defaults, results_dir, CliUi(), workers, scheduler, retry_failed, retry_shared,
                             best_known_file, matrix_workers=matrix_workers))


@app.command()
def reproduce(
    what: str = typer.Argument(..., metavar="STUDY", help="table1 (Table I), paths (Fig. 3), scaling, anytime, "
                               "another scenario of mrtpp/scenarios/ (e.g. smoke), or a scenario TOML file."),
    trials: Optional[int] = typer.Option(None, "--trials", show_default="the scenario's",
                                         help="Grids: the trials (instance draws)."),
    time_limit_s: Optional[float] = typer.Option(None, "--time-limit", show_default="the scenario's",
                                                 help="Grids, scaling: the failure limit (s)."),
    budget_s: Optional[float] = typer.Option(None, "--budget", show_default="the scenario's",
                                             help="Grids, scaling: the anytime search budget (s)."),
    solvers: Optional[str] = typer.Option(None, "--solvers", metavar="NAMES", show_default="all the scenario's",
                                          help="Grids, scaling, anytime: run only these of the scenario's solvers "
                                          "(labels or names, comma-separated)."),
    workers: Optional[int] = typer.Option(None, "--workers", show_default="1", help="Grids, anytime: solves at a "
                                          "time (1: honest timings; more share the cores and inflate the stored "
                                          "times)."),
    matrix_workers: Optional[int] = typer.Option(None, "--matrix-workers", show_default="all cores",
                                                 help="Grids, scaling: processes building the cost matrices."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", metavar="ADDRESS", show_default="local processes",
                                            help="Grids, scaling: Dask scheduler address tcp://host:8786, "
                                            "solves and matrices on its workers."),
    queries: Optional[int] = typer.Option(None, "--queries", show_default="the scenario's",
                                          help="Paths: start/goal pairs per map."),
    maps: Optional[list[str]] = typer.Option(None, "--map", metavar="ENV=FILE", show_default="the scenario's",
                                             help="Paths: a map in place of the scenario's for ENV, e.g. "
                                             "large=path/to/paper-large-map.json (repeatable)."),
    results_dir: Optional[Path] = typer.Option(None, "--results", metavar="DIR", show_default="results/STUDY",
                                               help="Results folder."),
    retry_failed: bool = typer.Option(False, "--retry-failed", help="Grids: run the stored timeouts and crashes "
                                      "again, replacing their rows."),
    retry_shared: bool = typer.Option(False, "--retry-shared", help="Grids: run again, one at a time, the stored "
                                      "runs that ran beside another solve (inflated times), replacing their rows."),
    best_known_file: Optional[Path] = typer.Option(None, "--best-known", show_default=BK_DEFAULT,
                                                   help=BK_HELP + " Grids only."),
) -> None:
    """Reproduce a whole experiment (resumable: finished runs are never redone).

    The scenario file's kind (grid, scaling, anytime, paths) names the study that runs it; an option
    its kind does not take is an error."""
    from mrtpp.core.study import ReproduceOptions, reproduce_study

    command = "mrtpp reproduce " + " ".join(sys.argv[sys.argv.index("reproduce") + 1:]) \
        if "reproduce" in sys.argv else None
    options = ReproduceOptions(results_dir=results_dir, trials=trials, time_limit_s=time_limit_s, budget_s=budget_s,
                               solvers=tuple(csv_list(solvers)) if solvers is not None else (), workers=workers,
                               matrix_workers=matrix_workers, scheduler=scheduler, queries=queries,
                               maps=tuple(maps or ()), retry_failed=retry_failed, retry_shared=retry_shared,
                               best_known_file=best_known_file, command=command)
    exit_with(reproduce_study(what, options, CliUi()))


@app.command()
def report(
    results_dir: Path = typer.Option(Path("results"), "--results", metavar="DIR",
                                     help="Results folder with runs.sqlite."),
    verify: int = typer.Option(0, "--verify", help="Also rerun up to this many stored deterministic runs per grid "
                               "and check they give the same routes (exit 1 if not)."),
    best_known_file: Optional[Path] = typer.Option(None, "--best-known", show_default=BK_DEFAULT, help=BK_HELP),
) -> None:
    """Rebuild every table and plot from the results store, without rerunning anything; list its grids.

    The gaps to the best-known come from the registry (--best-known) merged with the store's own table,
    and the merge is written back to the registry.
    """
    from mrtpp.experiments.verify import verify_grids
    from mrtpp.report.build import rebuild_grid, report_store

    from mrtpp.store.results import ResultsStore
    from mrtpp.store.best_known import registry_published
    from mrtpp.studies.common import rebuild_studies

    grids, rows, known, line = report_store(results_dir, best_known_file)
    out.print(line)
    published = registry_published(best_known_file)
    for name, data in sorted(grids.items()):
        out.print(rebuild_grid(name, data, rows, results_dir, known, published))
    with ResultsStore(results_dir) as store:
        for text in rebuild_studies(store, results_dir, CliUi()):
            out.print(text)
    if verify > 0:
        def on_check(grid, check):
            out.print(f"verify {grid}: {check.instance} t{check.trial} {check.solver}: "
                      f"{'same' if check.same else 'DIFFERENT'} ({check.detail})")
        checked, failed = verify_grids(grids, rows, sample=verify, cache_dir=results_dir / "cache", on_check=on_check)
        out.print(f"verify: {checked - failed} of {checked} reruns gave the stored routes")
        if failed:
            raise typer.Exit(1)


@store_app.command("upgrade")
def store_upgrade(
    results_dir: Path = typer.Option(Path("results"), "--results", metavar="DIR", help="Results folder to convert."),
) -> None:
    """Convert a results folder written by an earlier mrtpp, in place.

    An older store's schema, the JSON-lines records of the scaling and anytime studies and the paths
    study's per-map tables all go into runs.sqlite."""
    from mrtpp.store.upgrade import upgrade_folder

    for line in upgrade_folder(results_dir):
        out.print(line)
    out.print(f"`mrtpp report --results {results_dir}` rebuilds their tables")
