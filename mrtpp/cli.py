"""The ``mrtpp`` command line (Typer). Bad input: one line on stderr and exit code 2, never a traceback."""

from __future__ import annotations

import csv
import inspect
import json
import os
import signal
import sys
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from mrtpp.errors import InputError
from mrtpp.neural.cli import neural_astar_app

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Multi-robot task and path planning benchmarks (OVS + memory-aware auction).")
maps_app = typer.Typer(no_args_is_help=True, help="Built-in maps: list, draw, generate.")
app.add_typer(maps_app, name="maps")
app.add_typer(neural_astar_app, name="neural-astar")
store_app = typer.Typer(no_args_is_help=True, help="The results store: convert one written by an earlier mrtpp.")
app.add_typer(store_app, name="store")
best_app = typer.Typer(no_args_is_help=True, help="Best-known solutions, one registry for every results folder: "
                       "improve them with long searches, say who found them.")
app.add_typer(best_app, name="best-known")
console = Console(stderr=True, soft_wrap=True)
TIMING_WORKERS = 1  # solves at a time in a timing grid unless --workers says otherwise
BK_HELP = ("The best-known registry every results folder shares: read for the gaps, offered this store's "
           "best-knowns (default: $MRTPP_BEST_KNOWN, else results/best-known.json under the current folder).")
out = Console(soft_wrap=True, width=None if sys.stdout.isatty() else 160)


def _print_version(value: bool) -> None:
    """``--version`` / ``-V``: print ``mrtpp <version>`` (the installed package's, from pyproject.toml) and exit."""
    if not value:
        return
    from importlib import metadata

    try:
        version = metadata.version("mrtpp")
    except metadata.PackageNotFoundError:  # a source tree on sys.path without an install
        import mrtpp

        version = mrtpp.__version__
    print(f"mrtpp {version}")
    raise typer.Exit()


@app.callback()
def _app_options(
    version: bool = typer.Option(False, "--version", "-V", callback=_print_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    pass


def main() -> None:
    """Console-script entry point: run the app and turn bad input into one line and exit code 2."""
    try:
        app()
    except InputError as err:
        print(f"mrtpp: error: {err}", file=sys.stderr)
        sys.exit(2)


def _progress() -> Progress:
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TimeRemainingColumn(), console=console, transient=False)


def _csv_list(text: str) -> list[str]:
    return [item.strip() for item in text.split(",") if item.strip()]


@maps_app.command("list")
def maps_list() -> None:
    """List the built-in maps with their size and obstacle coverage."""
    from mrtpp.maps import builtin_map_names, covered_fraction, load_map

    for name in builtin_map_names():
        pmap = load_map(name)
        xmin, ymin, xmax, ymax = pmap.bounds
        out.print(f"{name:8s} {xmax - xmin:g} x {ymax - ymin:g} m, {len(pmap.obstacles)} obstacles, "
                  f"{100 * covered_fraction(pmap):.1f}% covered")


@maps_app.command("show")
def maps_show(
    map_spec: str = typer.Argument(..., metavar="MAP", help="Built-in name or path to a map file."),
    out_png: Path = typer.Option(Path("map.png"), "--out", help="PNG file to write."),
    robot_radius_m: Optional[float] = typer.Option(
        None, "--robot-radius", help="Robot radius for the collision polygons (m) (default: the map's own)."),
) -> None:
    """Draw a map: obstacles, collision polygons, task and depot areas."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mrtpp.maps import ROBOT_RADIUS_M, load_map
    from mrtpp.report.mapplot import plot_map

    pmap = load_map(map_spec)
    radius_m = robot_radius_m if robot_radius_m is not None else ROBOT_RADIUS_M.get(map_spec, 2.5)
    fig, ax = plt.subplots(figsize=(9, 6))
    plot_map(pmap, ax, robot_radius_m=radius_m)
    fig.savefig(out_png, dpi=150, bbox_inches="tight")
    plt.close(fig)
    out.print(f"wrote {out_png}")


@maps_app.command("generate")
def maps_generate(
    kind: str = typer.Argument(..., metavar="NAME", help="large, medium or small."),
    seed: int = typer.Option(..., "--seed", help="Generator seed."),
    out_file: Path = typer.Option(..., "--out", help="Map file to write (mrtpp-map/1)."),
) -> None:
    """Generate a map of the given kind with the project's seeded generator."""
    from mrtpp.maps import covered_fraction, generate_map, save_map

    pmap = generate_map(kind, seed)
    save_map(pmap, out_file)
    out.print(f"wrote {out_file}: {len(pmap.obstacles)} obstacles, {100 * covered_fraction(pmap):.1f}% covered")


@maps_app.command("figure")
def maps_figure(
    out_png: Path = typer.Option(Path("results/maps.png"), "--out", help="PNG file to write."),
    paper_maps: Optional[Path] = typer.Option(
        None, "--paper-maps", help="Folder holding the paper's paper-{large,medium,small}-map.json (not "
        "shipped with mrtpp), drawn above the built-in maps."),
) -> None:
    """Draw the built-in maps side by side, with the paper's three maps above them when --paper-maps is given."""
    from mrtpp.report.mapplot import write_maps_figure

    out.print(f"wrote {write_maps_figure(out_png, paper_maps)}")


@app.command()
def matrix(
    map_spec: str = typer.Option("large", "--map", help="Built-in map name or map file."),
    instance_spec: str = typer.Option(..., "--instance", help="Instance spec such as T200R20, or an "
                                      "mrtpp-instance/1 file (e.g. the paper's example instance)."),
    seed: int = typer.Option(0, "--seed", help="Instance seed."),
    planner: str = typer.Option("ovs", "--planner", help="Path planner (ovs, exact, ...)."),
    out_file: Path = typer.Option(..., "--out", help="Output .npz with points and matrices."),
    workers: Optional[int] = typer.Option(None, "--workers", help="Worker processes (default: all cores)."),
    robot_radius_m: float = typer.Option(2.5, "--robot-radius", help="Robot radius (m)."),
    cache: bool = typer.Option(True, "--cache/--no-cache", help="Use results/cache/."),
    compat: Optional[str] = typer.Option(None, "--compat", help="'reference': return legs as the released "
                                         "code takes them (the reverse of the depot-to-task paths)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Dask scheduler address tcp://host:8786: "
                                            "build the matrices on its workers (the same matrices)."),
) -> None:
    """Draw (or read) an instance and build its robot-task, task-task and task-robot cost matrices."""
    if compat not in (None, "reference", "default"):
        raise InputError(f"--compat '{compat}': expected 'reference' or 'default'")
    from mrtpp import registry
    from mrtpp.costs import build_cost_matrices
    from mrtpp.maps import load_map
    from mrtpp.scenario import draw_instance, load_instance

    registry.path_planner(planner)
    pmap = load_map(map_spec)
    if instance_spec.endswith(".json"):
        instance = load_instance(instance_spec)
    else:
        instance = draw_instance(pmap, instance_spec, seed, robot_radius_m=robot_radius_m)
    with _progress() as bar:
        task = bar.add_task(f"{planner} matrix {instance.name}", total=None)
        matrices = build_cost_matrices(
            pmap, instance, planner, robot_radius_m=robot_radius_m, workers=workers,
            return_legs="reversed" if compat == "reference" else "planned",
            cache_dir=Path("results/cache") if cache else None,
            progress=lambda done, total: bar.update(task, completed=done, total=total), scheduler=scheduler,
        )
    out_file.parent.mkdir(parents=True, exist_ok=True)
    np.savez(out_file, robots=instance.robots, tasks=instance.tasks, C_rt=matrices.C_rt, C_t=matrices.C_t,
             C_tr=matrices.C_tr, planner=planner, map=pmap.name, seed=seed,
             build_time_s=matrices.build_time_s)
    source = "cache (built earlier in" if matrices.cached else "built in"
    closing = ")" if matrices.cached else ""
    out.print(f"{instance.name} seed {seed} on {pmap.name}: {matrices.n_pairs} ordered pairs, {source} "
              f"{matrices.build_time_s:.2f} s{closing}, {matrices.n_pairs / matrices.build_time_s:,.0f} pairs/s"
              f" -> {out_file}")


@app.command()
def paths(
    map_spec: str = typer.Option(..., "--map", help="Built-in map name or map file."),
    cases_file: Path = typer.Option(..., "--cases", help="mrtpp-path-cases/1 file."),
    planners: str = typer.Option("ovs,exact", "--planners", help="Comma-separated planner names."),
    out_file: Path = typer.Option(Path("paths.csv"), "--out", help="CSV file to write."),
) -> None:
    """Plan every case of a path-cases file with each planner; one CSV row per case and planner.

    ``expansions`` is the number of nodes a node search (``astar``, ``jps``, ``neural-astar``) expanded,
    empty for the other planners.
    """
    from mrtpp import registry
    from mrtpp.maps import load_map
    from mrtpp.planning.cases import load_path_cases
    from mrtpp.planning.check import ShapelyCollisionCheck

    pmap = load_map(map_spec)
    cases = load_path_cases(cases_file, pmap)
    checker = ShapelyCollisionCheck(pmap, cases.robot_radius_m)
    names = _csv_list(planners)
    classes = {name: registry.path_planner(name) for name in names}
    rows = []
    with _progress() as bar:
        for name, cls in classes.items():
            planner = cls(pmap, robot_radius_m=cases.robot_radius_m)
            planner.plan(cases.starts[0], cases.goals[0])  # warm-up: compile before timing
            task = bar.add_task(f"{name:6s}", total=len(cases.starts))
            for index, (start, goal) in enumerate(zip(cases.starts, cases.goals)):
                begin = time.perf_counter()
                path = planner.plan(start, goal)
                time_ms = 1000.0 * (time.perf_counter() - begin)
                ok = path is not None
                expansions = getattr(planner, "last_expansions", None)
                rows.append({
                    "case": index, "planner": name,
                    "length_m": f"{path.length_m:.3f}" if ok else "",
                    "time_ms": f"{time_ms:.4f}", "waypoints": len(path.points) if ok else 0,
                    "collision_free": checker.path_collision_free(path.points) if ok else "",
                    "status": "ok" if ok else "failed",
                    "expansions": "" if expansions is None else expansions,
                })
                bar.advance(task)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    with out_file.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    for name in names:
        mine = [r for r in rows if r["planner"] == name]
        times = np.array([float(r["time_ms"]) for r in mine])
        lengths = np.array([float(r["length_m"]) for r in mine if r["status"] == "ok"])
        collisions = sum(1 for r in mine if r["collision_free"] is False)
        failed = sum(1 for r in mine if r["status"] != "ok")
        out.print(f"{name:6s} {len(mine)} cases: median {np.median(times):.3f} ms, mean {times.mean():.3f} ms, "
                  f"mean length {lengths.mean() if len(lengths) else float('nan'):.2f} m, "
                  f"{failed} failed, {collisions} colliding")
    out.print(f"wrote {out_file}")


@app.command()
def plan(
    problem_file: Path = typer.Option(..., "--problem", help="mrtpp-problem/1 file with cost matrices."),
    solver: str = typer.Option("auction", "--solver", help="Task solver name."),
    compat: Optional[str] = typer.Option(None, "--compat", help="'reference' = the released code's behaviour."),
    time_limit_s: float = typer.Option(600.0, "--time-limit", help="Time limit (s)."),
    budget_s: Optional[float] = typer.Option(None, "--budget", help="Search budget of an anytime solver (s)."),
    seed: int = typer.Option(0, "--seed", help="Seed passed to the solver."),
    out_file: Optional[Path] = typer.Option(None, "--out", help="mrtpp-solution/1 file to write."),
) -> None:
    """Solve one problem with one task solver and evaluate the routes with the one evaluator."""
    from mrtpp import registry
    from mrtpp.bounds import lower_bound_m
    from mrtpp.problem import evaluate, load_problem, solution_document

    cls = registry.task_solver(solver)
    problem = load_problem(problem_file)
    settings = {}
    if compat is not None:
        if compat not in ("reference", "default"):
            raise InputError(f"--compat '{compat}': expected 'reference' or 'default'")
        if "compat" not in inspect.signature(cls).parameters:
            raise InputError(f"solver '{solver}' has no --compat mode")
        settings["compat"] = compat
    if budget_s is not None:
        if not getattr(cls, "anytime", False):
            raise InputError(f"solver '{solver}' is not an anytime search; --budget applies to the min-max profiles")
        if not 0 < budget_s < time_limit_s:
            raise InputError(f"--budget {budget_s:g}: must be positive and below --time-limit {time_limit_s:g}")
        settings["budget_s"] = budget_s
    instance = cls(**settings)
    warm_up = getattr(instance, "warm_up", None)
    if warm_up is not None:
        warm_up()
    begin = time.perf_counter()
    try:
        solution = instance.solve(problem, time_limit=time_limit_s, seed=seed)
    except Exception as err:  # noqa: BLE001 - a solver failure is reported in one line, not a traceback
        console.print(f"mrtpp: solver '{solver}' failed on {problem.name}: {type(err).__name__}: {err}")
        raise typer.Exit(1)
    solve_time_s = time.perf_counter() - begin
    bound = lower_bound_m(problem)
    document = solution_document(problem, solution, solver=solver, solve_time_s=solve_time_s, lower_bound_m=bound)
    evaluation = evaluate(problem, solution)
    if out_file is not None:
        out_file.parent.mkdir(parents=True, exist_ok=True)
        out_file.write_text(json.dumps(document, indent=1))
    gap = 100.0 * (evaluation.max_distance_m / bound - 1.0) if bound > 0 else float("nan")
    quality = f"gap {gap:.2f}%" if evaluation.complete else "INCOMPLETE: tasks left out or repeated"
    out.print(f"{solver}{' (' + compat + ')' if compat else ''} on {problem.name}: "
              f"largest route {evaluation.max_distance_m:.2f} m (lower bound {bound:.2f} m, {quality}), "
              f"total {evaluation.total_distance_m:.2f} m, solve {1000 * solve_time_s:.2f} ms, "
              f"{'feasible' if evaluation.feasible else 'INFEASIBLE'}")
    for violation in evaluation.violations:
        out.print(f"  violation: {violation}")
    if out_file is not None:
        out.print(f"wrote {out_file}")
    if not evaluation.feasible:
        raise typer.Exit(1)


def _check_workers(workers: Optional[int]) -> None:
    if workers is not None and workers < 1:
        raise InputError(f"--workers {workers}: needs at least one worker")


def _executor(workers: Optional[int], scheduler: Optional[str], timing: bool = True):
    """The executor of the solves and the number of local processes for building matrices.

    A timing grid runs one solve at a time by default (``TIMING_WORKERS``): solves beside each other
    share cores and memory bandwidth and their times are inflated (see the README). Asking for more
    prints one line saying so. Matrices are built on every core either way (their time is not a solve).
    """
    from mrtpp.bench.executors import DaskExecutor, LocalExecutor

    _check_workers(workers)
    cores = os.cpu_count() or 1
    if scheduler:
        return DaskExecutor(scheduler), cores
    solves = workers or (TIMING_WORKERS if timing else cores)
    if timing and solves > 1:
        console.print(f"--workers {solves}: {solves} solves at a time share this machine's {cores} cores, so the "
                      f"solve times stored will be inflated (each row records how many ran at once)")
    return LocalExecutor(solves), cores


def _run_grid(config, defaults, results_dir: Path, workers: Optional[int], scheduler: Optional[str],
              retry_failed: bool = False, retry_shared: bool = False, best_known_file: Optional[Path] = None) -> None:
    """Run a grid with progress bars, store rows, rebuild its report, print the end table and summary.

    Everything is validated before the store is opened, so a command that ends with exit 2 writes
    nothing; the grid is stored under :func:`mrtpp.bench.config.grid_name` (its own tables when its
    settings differ from the scenario file ``defaults``).
    """
    from mrtpp.bench.config import config_to_dict, grid_name, validate_grid
    from mrtpp.bench.store import CoordinatorLock, ResultsStore

    validate_grid(config)
    executor, workers = _executor(workers, scheduler)
    with CoordinatorLock(results_dir), ResultsStore(results_dir) as store:
        name = store.claim_grid(grid_name(config, defaults), config_to_dict(config), config.identity())
        if name != config.name:
            console.print(f"grid '{name}': settings differ from the scenario's defaults, so it has tables of its own")
        _run_stored_grid(name, config, store, results_dir, executor, workers, retry_failed, retry_shared,
                         best_known_file)


@contextmanager
def _termination_as_interrupt():
    """Make SIGTERM stop a run the way Ctrl-C does: the running solve is killed, the store closed cleanly.

    A run started in the background (``nohup``, ``&``) ignores SIGINT, so ``kill PID`` is how it is
    stopped; without this the store would be left with its write-ahead log and the solve's process
    group running on. Forked solver processes inherit the handler and simply exit on SIGTERM.
    """
    coordinator = os.getpid()

    def interrupt(signum, frame):
        if os.getpid() != coordinator:
            os._exit(128 + signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _run_stored_grid(name: str, config, store, results_dir: Path, executor, workers: int,
                     retry_failed: bool, retry_shared: bool, best_known_file: Optional[Path] = None) -> None:
    """The run itself, on the open store this process coordinates, then the end table and summary."""
    from rich.table import Table

    from mrtpp.bench.runner import run_grid
    from mrtpp.best_known import offer_to_registry, registry_path
    from mrtpp.report.build import build_report, grid_rows
    from mrtpp.report.tables import summarise

    with _progress() as bar:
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
            with _termination_as_interrupt():
                summary = run_grid(config, results_dir, executor, workers=workers, redo_failed=retry_failed,
                                   redo_shared=retry_shared, store=store, on_matrix=on_matrix, on_start=on_start,
                                   on_row=on_row)
        except KeyboardInterrupt:
            console.print("interrupted: every finished run is stored; run the same command again to resume")
            raise typer.Exit(130)
    rows = store.rows()
    known = offer_to_registry(store.best_known(), best_known_file)
    best = {key: entry.max_distance_m for key, entry in known.items()}
    written = build_report(name, config, rows, results_dir, best_known=known)
    table = summarise(grid_rows(config, rows), [e.label for e in config.solvers], config.group_instances(), best)
    view = Table(title=f"{name}: largest route and solve time (mean ± std over trials)")
    for column in ("instance", "solver", "n", "time (s)", "largest (km)", "LB (km)", "gap %", "BK (km)", "gap BK %",
                   "fail", "infeas"):
        view.add_column(column, justify="right", no_wrap=True)
    for r in table.itertuples():
        view.add_row(r.instance, r.solver, str(r.trials), f"{r.time_s_mean:.3g} ± {r.time_s_std:.2g}",
                     f"{r.dist_km_mean:.2f} ± {r.dist_km_std:.2f}", f"{r.lb_km_mean:.2f}", f"{r.gap_pct_mean:.2f}",
                     f"{r.best_known_km:.2f}", f"{r.gap_best_known_pct_mean:.2f}", str(r.timeouts + r.crashes),
                     str(r.infeasible))
    out.print(view)
    timeouts = int(table["timeouts"].sum()) if not table.empty else 0
    crashes = int(table["crashes"].sum()) if not table.empty else 0
    infeasible = int(table["infeasible"].sum()) if not table.empty else 0
    out.print(f"runs: {summary.runs} new, {summary.skipped} already stored")
    out.print(f"in the grid: {timeouts} timeouts (scored as the paper scores them), {crashes} crashes, "
              f"{infeasible} infeasible solutions")
    out.print(f"wall time: {summary.wall_time_s:.1f} s; wrote " + ", ".join(str(p) for p in written))
    out.print(f"best-known solutions: {len(known)} in {registry_path(best_known_file)}")
    if crashes:
        raise typer.Exit(1)


@app.command()
def bench(
    spec: str = typer.Argument(..., metavar="SPEC", help="Instance spec such as T200R50."),
    trials: Optional[int] = typer.Option(None, "--trials", help="Trials (instance draws)."),
    solvers: Optional[str] = typer.Option(None, "--solvers", help="Comma-separated solver names, or 'all'."),
    map_spec: Optional[str] = typer.Option(None, "--map", help="Built-in map name or map file."),
    planner: Optional[str] = typer.Option(None, "--planner", help="Planner for the cost matrices."),
    time_limit_s: Optional[float] = typer.Option(None, "--time-limit", help="Failure limit per solve (s)."),
    budget_s: Optional[float] = typer.Option(None, "--budget", help="Search budget of the anytime baselines (s)."),
    workers: Optional[int] = typer.Option(None, "--workers", help="Solves at a time (default 1: honest timings; "
                                          "matrices always use every core)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Dask scheduler address tcp://host:8786."),
    results_dir: Path = typer.Option(Path("results"), "--results", help="Results folder (store, tables, plots)."),
    retry_failed: bool = typer.Option(False, "--retry-failed", help="Run the grid's stored timeouts and crashes "
                                      "again, replacing their rows (infeasible results are answers and stay)."),
    retry_shared: bool = typer.Option(False, "--retry-shared", help="Run again, one at a time, the grid's stored runs "
                                      "that ran beside another solve (inflated times), replacing their rows."),
    best_known_file: Optional[Path] = typer.Option(None, "--best-known", metavar="FILE", help=BK_HELP),
) -> None:
    """Benchmark one instance spec; defaults from mrtpp/scenarios/bench.toml.

    Other settings than the defaults (map, planner, limits, budget) make a grid of their own in the same
    results folder, named after what differs (``bench-T200R50-medium-limit60s``); trials and solvers
    extend the grid.
    """
    from dataclasses import replace

    from mrtpp.bench.config import Group, load_config, solver_entries, with_overrides
    from mrtpp.scenario import parse_spec

    name = parse_spec(spec).name
    defaults = load_config("bench")
    defaults = replace(defaults, name=f"bench-{name}", groups=(Group("", (name,)),))
    config, note = with_overrides(defaults, trials=trials, map=map_spec, planner=planner, time_limit_s=time_limit_s,
                                  budget_s=budget_s, solvers=solver_entries(solvers) if solvers else None)
    if note:
        console.print(note)
    _run_grid(config, defaults, results_dir, workers, scheduler, retry_failed, retry_shared, best_known_file)


@app.command()
def reproduce(
    what: str = typer.Argument(..., help="table1 (Table I), paths (Fig. 3), another grid of mrtpp/scenarios/ "
                               "(e.g. smoke), or a scenario TOML file."),
    trials: Optional[int] = typer.Option(None, "--trials", help="Override the scenario's trials."),
    time_limit_s: Optional[float] = typer.Option(None, "--time-limit", help="Override the failure limit (s)."),
    budget_s: Optional[float] = typer.Option(None, "--budget", help="Override the anytime search budget (s)."),
    workers: Optional[int] = typer.Option(None, "--workers", help="Solves at a time (default 1: honest timings; "
                                          "matrices always use every core)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Dask scheduler address tcp://host:8786."),
    tests: Optional[int] = typer.Option(None, "--tests", help="paths: start/goal pairs per map (default 1000)."),
    maps: Optional[list[str]] = typer.Option(None, "--map", help="paths: ENV=MAP replaces a map, e.g. "
                                             "large=path/to/paper-large-map.json (repeatable)."),
    results_dir: Path = typer.Option(Path("results"), "--results", help="Results folder."),
    retry_failed: bool = typer.Option(False, "--retry-failed", help="Run the grid's stored timeouts and crashes "
                                      "again, replacing their rows."),
    retry_shared: bool = typer.Option(False, "--retry-shared", help="Run again, one at a time, the grid's stored runs "
                                      "that ran beside another solve (inflated times), replacing their rows."),
    best_known_file: Optional[Path] = typer.Option(None, "--best-known", metavar="FILE", help=BK_HELP + " Grids "
                                                   "only: anytime, scaling and paths keep their own references."),
) -> None:
    """Reproduce a whole experiment (resumable: finished runs are never redone)."""
    if what == "anytime":
        _reproduce_anytime(workers, results_dir)
        return
    if what == "scaling":
        _reproduce_scaling(time_limit_s, budget_s, workers, scheduler, results_dir)
        return
    if what == "paths":
        _reproduce_paths(tests, maps or [], results_dir)
        return
    from mrtpp.bench.config import load_config, validate_grid, with_overrides
    from mrtpp.bench.estimate import estimate_seconds
    from mrtpp.bench.store import FAILED_STATUSES, ResultsStore

    defaults = load_config(what)
    config, note = with_overrides(defaults, trials=trials, time_limit_s=time_limit_s, budget_s=budget_s)
    if note:
        console.print(note)
    validate_grid(config)
    _check_workers(workers)
    rows = []
    if (results_dir / "runs.sqlite").exists():
        with ResultsStore(results_dir) as store:
            rows = store.rows()
    likely_s, worst_s, pending = estimate_seconds(config, rows, lambda row: (
        retry_failed and row["status"] in FAILED_STATUSES) or (retry_shared and (row["concurrent_solves"] or 1) > 1))
    where = "the cluster's workers" if scheduler else f"{workers or TIMING_WORKERS} local worker(s)"
    parallel = 1 if scheduler else (workers or TIMING_WORKERS)
    console.print(f"{config.name}: {pending} runs to do; estimated {likely_s / parallel / 3600:.1f} h of solving "
                  f"(worst case, every run to its {config.time_limit_s:g} s limit: {worst_s / parallel / 3600:.1f} h)"
                  f" on {where}, plus cost-matrix building")
    _run_grid(config, defaults, results_dir, workers, scheduler, retry_failed, retry_shared, best_known_file)


def _reproduce_anytime(workers: Optional[int], results_dir: Path) -> None:
    """Quality against time of the anytime baselines, resumable through results/anytime.jsonl."""
    from mrtpp.bench.anytime import load_anytime, run_anytime, solve_records
    from mrtpp.bench.scaling import Records
    from mrtpp.report.anytime import write_anytime

    _check_workers(workers)
    config = load_anytime("anytime")
    records = Records(results_dir / "anytime.jsonl")
    command = "mrtpp reproduce " + " ".join(sys.argv[sys.argv.index("reproduce") + 1:]) if "reproduce" in sys.argv \
        else "mrtpp reproduce anytime"

    def note(text: str) -> None:
        console.print(f"[{time.strftime('%H:%M:%S')}] {text}")

    run_anytime(config, records, workers=workers or 1, cache_dir=results_dir / "cache", note=note)
    provenance = records.find(kind="provenance", study="anytime") or {}
    written = write_anytime(results_dir, solve_records(records, config), provenance, command)
    out.print("wrote " + ", ".join(str(path) for path in written))


def _reproduce_scaling(time_limit_s: Optional[float], budget_s: Optional[float], workers: Optional[int],
                       scheduler: Optional[str], results_dir: Path) -> None:
    """The scaling study and the OVS-vs-exact comparison, resumable through results/scaling.jsonl."""
    from mrtpp.bench.scaling import Records, compare_on_table1, run_scaling, scaling_config, solve_records
    from mrtpp.report.scaling import write_scaling

    _check_workers(workers)
    config = scaling_config(time_limit_s, budget_s)
    workers = workers or 1
    records = Records(results_dir / "scaling.jsonl")
    cache_dir = results_dir / "cache"
    command = "mrtpp reproduce " + " ".join(sys.argv[sys.argv.index("reproduce") + 1:]) if "reproduce" in sys.argv \
        else "mrtpp reproduce scaling"
    console.print(f"scaling: {', '.join(g for group in config.groups for g in group.instances)}; solvers "
                  f"{', '.join(e.label for e in config.solvers)}; {config.time_limit_s:g} s limit, "
                  f"{config.budget_s:g} s budget; matrices on {workers} worker(s)")

    def note(text: str) -> None:
        console.print(f"[{time.strftime('%H:%M:%S')}] {text}")

    compare_on_table1(records, time_limit_s=config.time_limit_s, workers=workers, cache_dir=cache_dir, note=note)
    run_scaling(config, records, workers=workers, cache_dir=cache_dir, scheduler=scheduler, note=note)
    provenance = records.find(kind="provenance", study="scaling") or {}
    written = write_scaling(results_dir, records.items, solve_records(records, "scaling", config),
                            solve_records(records, "table1"), provenance, command)
    out.print("wrote " + ", ".join(str(path) for path in written))


def _reproduce_paths(tests: Optional[int], maps: list[str], results_dir: Path) -> None:
    """Fig. 3: every path planner on the same seeded pairs of each map; exit 1 if a path collided."""
    from mrtpp.bench.paths import load_paths_config, paths_markdown, run_paths_experiment
    from mrtpp.report.paths import write_paths_report

    overrides = {}
    for item in maps:
        env, sep, spec = item.partition("=")
        if not sep or not env or not spec:
            raise InputError(f"--map '{item}': expected ENV=MAP, e.g. large=path/to/map.json")
        overrides[env] = spec
    config = load_paths_config("paths", map_overrides=overrides)
    with _progress() as bar:
        tasks = {}

        def progress(label, done, total):
            if label not in tasks:
                tasks[label] = bar.add_task(label, total=total)
            bar.update(tasks[label], completed=done, total=total)

        table = run_paths_experiment(config, results_dir, tests=tests, progress=progress)
    write_paths_report(table, results_dir, config)
    out.print(paths_markdown(table))
    out.print(f"wrote {results_dir / 'paths.csv'}, {results_dir / 'paths.md'}, {results_dir / 'paths.png'}")
    if int(table["collisions"].sum()) > 0:
        console.print("some returned paths collide (see the collisions column)")
        raise typer.Exit(1)


@app.command()
def report(
    results_dir: Path = typer.Option(Path("results"), "--results", help="Results folder with runs.sqlite."),
    verify: int = typer.Option(0, "--verify", metavar="N", help="Also rerun up to N stored deterministic runs "
                               "per grid and check they give the same routes (exit 1 if not)."),
    best_known_file: Optional[Path] = typer.Option(None, "--best-known", metavar="FILE", help=BK_HELP),
) -> None:
    """Rebuild every table and plot from the results store, without rerunning anything; list its grids.

    The gaps to the best-known come from the registry (--best-known) merged with the store's own table,
    and the merge is written back to the registry.
    """
    from mrtpp.bench.config import config_from_dict
    from mrtpp.bench.store import ResultsStore
    from mrtpp.best_known import offer_to_registry, registry_path
    from mrtpp.report.build import build_report, grid_rows

    if not (results_dir / "runs.sqlite").exists():
        raise InputError(f"{results_dir}: no runs.sqlite here; run `mrtpp bench` first")
    with ResultsStore(results_dir) as store:
        grids, rows, stored_best = store.grids(), store.rows(), store.best_known()
    known = offer_to_registry(stored_best, best_known_file)
    out.print(f"{results_dir / 'runs.sqlite'}: {len(grids)} grid(s), {len(rows)} stored runs; {len(stored_best)} "
              f"best-known solutions stored, {len(known)} in {registry_path(best_known_file)}")
    for name, data in sorted(grids.items()):
        config = config_from_dict(data)
        written = build_report(name, config, rows, results_dir, best_known=known)
        out.print(f"{name}: {len(grid_rows(config, rows))} runs; map {config.map}, {config.planner}, limit "
                  f"{config.time_limit_s:g} s, budget {config.budget_s:g} s -> " + ", ".join(str(p) for p in written))
    if verify > 0:
        _verify_grids(grids, rows, verify, results_dir)


def _verify_grids(grids: dict, rows: list[dict], sample: int, results_dir: Path) -> None:
    """``report --verify``: rerun stored deterministic runs of every grid; exit 1 on any difference."""
    from mrtpp.bench.config import config_from_dict
    from mrtpp.bench.verify import verify

    failed = checked = 0
    for name, data in sorted(grids.items()):
        def on_check(check, grid=name):
            out.print(f"verify {grid}: {check.instance} t{check.trial} {check.solver}: "
                      f"{'same' if check.same else 'DIFFERENT'} ({check.detail})")
        checks = verify(config_from_dict(data), rows, sample=sample, cache_dir=results_dir / "cache",
                        workers=os.cpu_count() or 1, on_check=on_check)
        checked += len(checks)
        failed += sum(not c.same for c in checks)
    out.print(f"verify: {checked - failed} of {checked} reruns gave the stored routes")
    if failed:
        raise typer.Exit(1)


@store_app.command("upgrade")
def store_upgrade(
    results_dir: Path = typer.Option(Path("results"), "--results", help="Results folder with runs.sqlite."),
) -> None:
    """Convert a results store written by an earlier mrtpp to the current schema, in place."""
    from mrtpp.bench.store import upgrade_store

    grids, rekeyed = upgrade_store(results_dir)
    out.print(f"{results_dir / 'runs.sqlite'}: converted {grids} grid(s), {rekeyed} runs re-keyed; "
              f"`mrtpp report --results {results_dir}` rebuilds their tables")


@best_app.command("improve")
def best_known_improve(
    spec: str = typer.Argument(..., metavar="SPEC", help="Instance spec such as T200R50 (draws as in mrtpp bench)."),
    trials: int = typer.Option(1, "--trials", help="Draws 0..N-1 of the spec."),
    budget_s: float = typer.Option(60.0, "--budget", help="Search budget of every solve (s)."),
    seeds: int = typer.Option(1, "--seeds", help="Solver seeds per draw and solver."),
    solvers: Optional[str] = typer.Option(None, "--solvers", help="Anytime solvers (default: lkh3-minmax, "
                                          "auction-ls, ortools-minmax)."),
    map_spec: Optional[str] = typer.Option(None, "--map", help="Built-in map name or map file."),
    planner: Optional[str] = typer.Option(None, "--planner", help="Planner for the cost matrices."),
    workers: Optional[int] = typer.Option(None, "--workers", help="Solver processes (default: CPU cores)."),
    results_dir: Path = typer.Option(Path("results"), "--results", help="Results folder (its store)."),
    best_known_file: Optional[Path] = typer.Option(None, "--best-known", metavar="FILE", help=BK_HELP),
) -> None:
    """Spend long budgets of the strongest anytime solvers to lower the stored best-known solutions."""
    from dataclasses import replace

    from mrtpp.bench.config import Group, load_config, validate_grid
    from mrtpp.bench.improve import default_improvers, improve, improvement_config
    from mrtpp.bench.store import CoordinatorLock, ResultsStore
    from mrtpp.best_known import load_best_known, merge, offer_to_registry, registry_path
    from mrtpp.scenario import parse_spec

    if trials < 1 or seeds < 1 or not budget_s > 0:
        raise InputError("--trials and --seeds must be at least 1 and --budget positive")
    name = parse_spec(spec).name
    base = replace(load_config("bench"), name=f"best-known-{name}", groups=(Group("", (name,)),), trials=trials,
                   **{k: v for k, v in {"map": map_spec, "planner": planner}.items() if v is not None})
    config = improvement_config(base, tuple(_csv_list(solvers)) if solvers else default_improvers(), budget_s)
    validate_grid(config)
    executor, workers = _executor(workers, None, timing=False)
    with CoordinatorLock(results_dir), ResultsStore(results_dir) as store:
        before = merge(load_best_known(registry_path(best_known_file)), store.best_known())
        with _progress() as bar:
            task = bar.add_task("improve", total=None)

            def on_result(instance, solver, seed, largest_m, improved):
                found = "no feasible answer" if largest_m is None else f"{largest_m:.1f} m"
                bar.update(task, advance=1, description=f"{instance} {solver} seed {seed}: {found}"
                                                        f"{' (new best)' if improved else ''}")

            improved = improve(config, store, executor, seeds=seeds, workers=workers, cache_dir=results_dir / "cache",
                               on_start=lambda count: bar.update(task, total=count), on_result=on_result)
        merged = offer_to_registry(store.best_known(), best_known_file)
    for key, entry in sorted(merged.items(), key=lambda item: item[1].instance):
        if entry.instance.endswith(tuple(f":{name}-t{trial}" for trial in range(trials))):
            old = before.get(key)
            was = f"{old.max_distance_m:.1f} m" if old else "none"
            out.print(f"{entry.instance}: {entry.max_distance_m:.1f} m by {entry.solver} (was {was})")
    out.print(f"{improved} best-known solution(s) improved; registry {registry_path(best_known_file)}")


@best_app.command("show")
def best_known_show(
    results_dir: Optional[Path] = typer.Option(None, "--results", help="Also a line per grid of this folder's "
                                               "store (as its markdown report gives it)."),
    best_known_file: Optional[Path] = typer.Option(None, "--best-known", metavar="FILE", help=BK_HELP),
) -> None:
    """Say who found the registry's best-known solutions, over all of it and per grid of a results folder."""
    from mrtpp.bench.config import config_from_dict
    from mrtpp.bench.store import ResultsStore
    from mrtpp.best_known import attribution_line, load_best_known, merge, registry_path
    from mrtpp.report.build import best_known_attribution, grid_rows

    path = registry_path(best_known_file)
    known = load_best_known(path)
    grids, rows = {}, []
    if results_dir is not None:
        if not (results_dir / "runs.sqlite").exists():
            raise InputError(f"{results_dir}: no runs.sqlite here")
        with ResultsStore(results_dir) as store:
            grids, rows, stored = store.grids(), store.rows(), store.best_known()
        known = merge(known, stored)  # what `mrtpp report` would use (nothing is written)
    out.print(f"{path}: " + attribution_line(known, known, what="its"))
    for name, data in sorted(grids.items()):
        out.print(f"{name}: " + best_known_attribution(grid_rows(config_from_dict(data), rows), known))


def _perf_inflation() -> None:
    """``perf --inflation``: the perf T200R20 instance (exact matrices) solved alone and beside a search."""
    from mrtpp.bench.inflation import BUSY_SOLVER, measure_inflation
    from mrtpp.costs import build_cost_matrices
    from mrtpp.maps import load_map
    from mrtpp.perf.workloads import PERF_SEED
    from mrtpp.problem import Problem
    from mrtpp.scenario import draw_instance

    pmap = load_map("large")
    instance = draw_instance(pmap, "T200R20", PERF_SEED)
    matrices = build_cost_matrices(pmap, instance, "exact", workers=os.cpu_count() or 1, cache_dir=None)
    problem = Problem.from_matrices("T200R20", instance.robots, instance.tasks, matrices.C_rt, matrices.C_t,
                                    matrices.C_tr, map=pmap.name)
    with console.status("inflation") as status:
        result = measure_inflation(problem, progress=lambda text: status.update(f"inflation: {text}"))
    for name, figures in result.items():
        out.print(f"{name}: {1000 * figures['alone_s']:.2f} ms alone, {1000 * figures['beside_s']:.2f} ms beside "
                  f"{BUSY_SOLVER}: {figures['ratio']:.2f}x (medians of 5, interleaved)")


@app.command()
def perf(
    quick: bool = typer.Option(False, "--quick", help="Fewer repetitions of the same workloads."),
    out_file: Path = typer.Option(Path("results/perf.json"), "--out", help="JSON file to write."),
    check_file: Optional[Path] = typer.Option(None, "--check", help="Baseline file: time the working tree beside "
                                              "the revision it names; fail on regressions."),
    against: Optional[str] = typer.Option(None, "--against", help="Time the working tree beside this revision "
                                          "(commit, tag, HEAD~1); fail on regressions."),
    tolerance: float = typer.Option(0.30, "--tolerance", help="Allowed slowdown against the revision (0.30 = 30%)."),
    save_baseline_file: Optional[Path] = typer.Option(None, "--save-baseline", help="Write a baseline file naming "
                                                      "HEAD and its quality figures (the code must be committed)."),
    inflation: bool = typer.Option(False, "--inflation", help="Instead: time solves alone and beside a busy "
                                   "search (what a second --workers would do to every stored time)."),
) -> None:
    """Time fixed workloads (medians); with --check or --against, beside another revision in the same run."""
    from mrtpp.perf.check import load_baseline
    from mrtpp.perf.session import run_perf, save_current_baseline
    from mrtpp.perf.workers import WorkerError

    if inflation:
        _perf_inflation()
        return
    if not tolerance > 0:
        raise InputError(f"--tolerance {tolerance:g}: expected a positive fraction (0.30 = 30%)")
    if save_baseline_file is not None and (check_file or against):
        raise InputError("--save-baseline measures HEAD alone; give it without --check and --against")
    begin = time.perf_counter()
    try:
        with console.status("perf") as status:
            def progress(text: str) -> None:
                status.update(f"perf: {text}")

            if save_baseline_file is not None:
                path, baseline = save_current_baseline(save_baseline_file, quick, progress)
                out.print(f"wrote {path}: revision {baseline.revision[:12]}, {len(baseline.quality)} quality figures")
                return
            baseline = load_baseline(check_file) if check_file else None
            finished = run_perf(quick, baseline=baseline, against=against, tolerance=tolerance, progress=progress)
    except WorkerError as err:
        print(f"perf: {err}", file=sys.stderr)
        raise typer.Exit(1) from None
    out_file.parent.mkdir(parents=True, exist_ok=True)
    out_file.write_text(json.dumps(finished.document, indent=1))
    _print_perf(finished, quick, time.perf_counter() - begin)
    out.print(f"wrote {out_file}")
    for line in finished.notes:
        print(f"perf: {line}", file=sys.stderr)
    if finished.revision is not None:
        for line in finished.problems:
            print(f"perf regression: {line}", file=sys.stderr)
        if finished.problems:
            raise typer.Exit(1)
        metrics, quality = finished.document["metrics"], finished.document["quality"]
        timed = sum(1 for metric in metrics.values() if metric["checked"] and "ratio" in metric)
        speed = f"{timed} metrics within {100 * tolerance:.0f}%" if finished.side_by_side else "timings not compared"
        out.print(f"perf check against revision {finished.revision[:12]}: pass ({speed}, {len(quality)} quality "
                  "figures)")


def _print_perf(finished, quick: bool, elapsed_s: float) -> None:
    """The end-of-run table: medians per tree and, side by side, the paired ratio and its spread."""
    from rich.table import Table

    from mrtpp.perf.check import BASELINE, TESTED

    view = Table(title=f"mrtpp perf{' --quick' if quick else ''} ({elapsed_s:.0f} s)")
    columns = ["metric", TESTED] + ([BASELINE, "ratio", "ratio IQR %"] if finished.side_by_side else []) + ["reps"]
    for column in columns:
        view.add_column(column, justify="right")
    for name, metric in finished.document["metrics"].items():
        median = metric["median"]
        cells = [name + ("" if metric["checked"] else " (not checked)"), f"{median[TESTED]:.4g} {metric['unit']}"]
        if finished.side_by_side and "ratio" in metric:
            cells += [f"{median[BASELINE]:.4g} {metric['unit']}", f"{metric['ratio']:.2f}",
                      f"{metric['ratio_spread_pct']:.1f}"]
        elif finished.side_by_side:
            cells += ["new", "", ""]
        cells.append(f"{metric['repetitions']}{' (2nd look)' if metric.get('measurements') == 2 else ''}")
        view.add_row(*cells)
    out.print(view)