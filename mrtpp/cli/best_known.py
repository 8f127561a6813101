"""``mrtpp best-known``: improve the registry's best-known solutions, say who found them."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from mrtpp.cli.app import best_app
from mrtpp.cli.ui import BK_DEFAULT, BK_HELP, CliUi, csv_list, out, progress_bars


@best_app.command("improve")
def best_known_improve(
    spec: str = typer.Argument(..., metavar="SPEC", help="Instance spec such as T200R50 (draws as in mrtpp bench)."),
    trials: int = typer.Option(1, "--trials", help="Draws 0..N-1 of the spec."),
    budget_s: float = typer.Option(60.0, "--budget", help="Search budget of every solve (s)."),
    solver_seeds: int = typer.Option(1, "--solver-seeds", help="Solver seeds 0..N-1 per draw and solver."),
    solvers: Optional[str] = typer.Option(None, "--solvers", metavar="NAMES",
                                          show_default="the solvers declaring the 'improver' role",
                                          help="Anytime solvers, comma-separated."),
    map_spec: Optional[str] = typer.Option(None, "--map", metavar="NAME|FILE", show_default="mrtpp bench's",
                                           help="Built-in map name or map file."),
    planner: Optional[str] = typer.Option(None, "--planner", show_default="mrtpp bench's",
                                          help="Planner for the cost matrices."),
    workers: int = typer.Option(1, "--workers", help="Solves at a time."),
    matrix_workers: Optional[int] = typer.Option(None, "--matrix-workers", show_default="all cores",
                                                 help="Processes building the cost matrices."),
    results_dir: Path = typer.Option(Path("results"), "--results", metavar="DIR", help="Results folder (its store)."),
    best_known_file: Optional[Path] = typer.Option(None, "--best-known", show_default=BK_DEFAULT, help=BK_HELP),
) -> None:
    """Spend long budgets of the strongest anytime solvers to lower the stored best-known solutions."""
    from mrtpp.harness.executors import check_workers
    from mrtpp.experiments.improve import improve_registry, improvement_grid
    from mrtpp.studies.grid import executor_for

    config = improvement_grid(spec, trials=trials, budget_s=budget_s, seeds=solver_seeds, map_spec=map_spec,
                              planner=planner, solvers=tuple(csv_list(solvers)) if solvers else None)
    check_workers(matrix_workers, "--matrix-workers")
    executor, cores = executor_for(CliUi(), workers, None, timing=False)
    with progress_bars() as bar:
        task = bar.add_task("improve", total=None)

        def on_result(instance, solver, seed, largest_m, improved):
            found = "no feasible answer" if largest_m is None else f"{largest_m:.1f} m"
            bar.update(task, advance=1, description=f"{instance} {solver} seed {seed}: {found}"
                                                    f"{' (new best)' if improved else ''}")

        lines = improve_registry(config, results_dir, executor, seeds=solver_seeds, workers=matrix_workers or cores,
                                 best_known_file=best_known_file, on_start=lambda count: bar.update(task, total=count),
                                 on_result=on_result)
    for line in lines:
        out.print(line)


@best_app.command("show")
def best_known_show(
    results_dir: Optional[Path] = typer.Option(None, "--results", metavar="DIR", show_default="the registry alone",
                                               help="Also a line per grid of this folder's store (as its markdown "
                                               "report gives it)."),
    best_known_file: Optional[Path] = typer.Option(None, "--best-known", show_default=BK_DEFAULT, help=BK_HELP),
) -> None:
    """Say who found the registry's best-known solutions, over all of it and per grid of a results folder."""
    from mrtpp.report.build import attribution_lines

    for line in attribution_lines(best_known_file, results_dir):
        out.print(line)
