"""One problem at a time: ``mrtpp matrix`` (cost matrices), ``mrtpp paths`` (path cases), ``mrtpp plan``
(one solve, timed as a benchmark times it), ``mrtpp convert`` (other formats to ``mrtpp-problem/1``) and
``mrtpp bounds`` (every lower bound of a problem)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from mrtpp.cli.app import app
from mrtpp.cli.ui import console, csv_list, out, print_table, progress_bars


@app.command()
def matrix(
    map_spec: str = typer.Option("large", "--map", metavar="NAME|FILE", help="Built-in map name or map file."),
    instance_spec: str = typer.Option(..., "--instance", metavar="SPEC|FILE", help="Instance spec such as T200R20, "
                                      "or an mrtpp-instance/1 file (e.g. the paper's example instance)."),
    seed: int = typer.Option(0, "--seed", help="Instance seed: the draw of the spec."),
    planner: str = typer.Option("ovs", "--planner", help="Path planner (ovs, exact, astar, jps, rrtstar, ...)."),
    out_file: Optional[Path] = typer.Option(None, "--out", show_default="results/problems/MAP-SPEC-sSEED-PLANNER.json",
                                            help="FILE.json: an mrtpp-problem/1 file (for mrtpp plan --problem "
                                            "and a grid's problems); FILE.npz: the points and matrices alone."),
    max_tasks: int = typer.Option(15, "--max-tasks", help="Tasks per robot (L_max) of the problem file."),
    max_distance_m: float = typer.Option(15000.0, "--max-distance", help="Route length per robot (D_max) of the "
                                         "problem file (m)."),
    robot_radius_m: float = typer.Option(2.5, "--robot-radius", help="Robot radius of the draw and the paths (m)."),
    matrix_workers: Optional[int] = typer.Option(None, "--matrix-workers", show_default="all cores",
                                                 help="Processes building the matrices."),
    cache: bool = typer.Option(True, "--cache/--no-cache", help="Use results/cache/."),
    compat: Optional[str] = typer.Option(None, "--compat", show_default="default", help="'reference': return legs "
                                         "as the released code takes them (the reverse of the depot-to-task paths)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", metavar="ADDRESS", show_default="local processes",
                                            help="Dask scheduler address tcp://host:8786: build the matrices on "
                                            "its workers (the same matrices)."),
) -> None:
    """Draw (or read) an instance and build its robot-task, task-task and task-robot cost matrices."""
    from mrtpp.harness.executors import check_workers
    from mrtpp.harness.matrix import matrix_job

    check_workers(matrix_workers, "--matrix-workers")
    job = matrix_job(map_spec, instance_spec, seed=seed, planner=planner, robot_radius_m=robot_radius_m, compat=compat,
                     max_tasks=max_tasks, max_distance_m=max_distance_m, out_file=out_file)
    with progress_bars() as bar:
        task = bar.add_task(job.label, total=None)
        matrices = job.build(workers=matrix_workers, cache_dir=Path("results/cache") if cache else None,
                             scheduler=scheduler, progress=lambda done, total: bar.update(task, completed=done,
                                                                                          total=total))
    out.print(job.summary(matrices, job.save(matrices)))


@app.command()
def paths(
    map_spec: str = typer.Option(..., "--map", metavar="NAME|FILE", help="Built-in map name or map file."),
    cases_file: Path = typer.Option(..., "--cases", help="mrtpp-path-cases/1 file."),
    planners: str = typer.Option("ovs,exact", "--planners", metavar="NAMES", help="Comma-separated planner names."),
    out_file: Optional[Path] = typer.Option(None, "--out", show_default="results/cases/CASES.csv (CASES: the "
                                            "cases file's name)", help="CSV file to write (its folder made if needed)."),
) -> None:
    """Plan every case of a path-cases file with each planner; one CSV row per case and planner.

    The expansions column is the number of nodes a node search (astar, jps, neural-astar) expanded,
    empty for the other planners.
    """
    from mrtpp.harness.queries import case_summaries, plan_cases, write_case_rows
    from mrtpp.maps import load_map
    from mrtpp.planning.cases import load_path_cases

    pmap = load_map(map_spec)
    cases = load_path_cases(cases_file, pmap)
    names = csv_list(planners)
    with progress_bars() as bar:
        tasks = {}

        def progress(name, done, total):
            if name not in tasks:
                tasks[name] = bar.add_task(f"{name:6s}", total=total)
            bar.update(tasks[name], completed=done)

        rows = plan_cases(pmap, cases, names, progress)
    out_file = out_file or Path("results/cases") / f"{cases_file.stem}.csv"
    write_case_rows(rows, out_file)
    for line in case_summaries(rows, names):
        out.print(line)
    out.print(f"wrote {out_file}")


@app.command()
def plan(
    problem_file: Path = typer.Option(..., "--problem", help="Problem file of any format mrtpp reads as it "
                                      "stands: mrtpp-problem/1 (mrtpp matrix --out FILE.json, mrtpp convert), a "
                                      "min-max mTSP file, or a registered format of your own."),
    solver: str = typer.Option("auction", "--solver", metavar="NAME", help="Task solver name."),
    compat: Optional[str] = typer.Option(None, "--compat", show_default="default",
                                         help="'reference' = the released code's behaviour."),
    time_limit_s: float = typer.Option(600.0, "--time-limit", help="Time limit (s)."),
    budget_s: Optional[float] = typer.Option(None, "--budget", show_default="the solver's own",
                                             help="Search budget of an anytime solver (s)."),
    solver_seed: int = typer.Option(0, "--solver-seed", help="Seed passed to the solver."),
    out_file: Optional[Path] = typer.Option(None, "--out", show_default="none written",
                                            help="mrtpp-solution/1 file to write."),
) -> None:
    """Solve one problem with one task solver and evaluate the routes with the one evaluator."""
    from mrtpp.harness.plan import SolveFailed, plan_problem

    try:
        planned = plan_problem(problem_file, solver, compat=compat, time_limit_s=time_limit_s, budget_s=budget_s,
                               seed=solver_seed)
    except SolveFailed as err:
        console.print(f"mrtpp: {err}")
        raise typer.Exit(1)
    if out_file is not None:
        planned.write(out_file)
    out.print(planned.summary())
    for violation in planned.evaluation.violations:
        out.print(f"  violation: {violation}")
    if out_file is not None:
        out.print(f"wrote {out_file}")
    if not planned.evaluation.feasible:
        raise typer.Exit(1)


@app.command()
def convert(
    instance_file: Path = typer.Argument(..., metavar="FILE", help="An instance file of any format mrtpp reads: "
                                         "TSPLIB (.tsp, .atsp), min-max mTSP, or a registered format of your own."),
    out_file: Path = typer.Option(..., "--out", help="mrtpp-problem/1 file to write."),
    robots: Optional[int] = typer.Option(None, "--robots", show_default="an mTSP file's own",
                                         help="Robots (a TSPLIB file names none: give --robots or --depots)."),
    depots: Optional[str] = typer.Option(None, "--depots", metavar="IDS", show_default="node 1",
                                         help="Depot node ids (1-based): one for every robot, or one per robot, "
                                         "comma-separated."),
    real_distances: Optional[bool] = typer.Option(None, "--real/--rounded", show_default="the format's",
                                                  help="Unrounded Euclidean lengths, or TSPLIB's rounding."),
    max_tasks: Optional[int] = typer.Option(None, "--max-tasks", show_default="no limit", help="Tasks per robot."),
    max_distance: Optional[float] = typer.Option(None, "--max-distance", show_default="no limit",
                                                 help="Route length per robot."),
) -> None:
    """Convert an instance file of another format into an mrtpp-problem/1 file (mrtpp plan, grids)."""
    from mrtpp.sources.formats import convert as convert_file

    ids = [int(item) for item in csv_list(depots)] if depots else None
    problem = convert_file(instance_file, out_file, robots=robots, depots=ids[0] if ids and len(ids) == 1 else ids,
                           real_distances=real_distances, max_tasks=max_tasks, max_distance=max_distance)
    out.print(f"wrote {out_file}: {problem.name}, {problem.n_robots} robots, {problem.n_tasks} tasks")


@app.command()
def bounds(
    problem_files: list[Path] = typer.Argument(..., metavar="FILE...", help="Problem files of any format "
                                               "mrtpp reads (mrtpp-problem/1, TSPLIB with one robot, mTSP)."),
) -> None:
    """Every lower bound on the largest route of each problem (mrtpp/core/bounds.py).

    The farthest round trip, the matching bound, the depot-forest bound and the best of them."""
    from mrtpp.core.bounds import lower_bounds
    from mrtpp.sources.formats import read_instance

    rows = []
    for path in problem_files:
        problem = read_instance(path)
        found = lower_bounds(problem)
        rows.append([path.name, f"{problem.n_robots}", f"{problem.n_tasks}", f"{found.round_trip_m:.2f}",
                     f"{found.matching_m:.2f}", f"{found.forest_m:.2f}", f"{found.best_m:.2f}"])
    print_table("lower bounds on the largest route", ("file", "robots", "tasks", "round trip", "matching", "forest",
                                                      "best"), rows)
