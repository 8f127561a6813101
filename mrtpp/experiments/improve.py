"""``mrtpp best-known improve``: spend long budgets of the strongest anytime solvers on stored draws.

Each draw of the spec (the same seeds, matrices and limits as ``mrtpp bench``, so the same problem
hashes) goes to every improver with several solver seeds, each solve isolated and timed as in a
benchmark; every feasible answer is offered to the store's best-known table
(:meth:`mrtpp.store.results.ResultsStore.offer_best`). Nothing is written to the runs table: these are
searches for references, not measurements.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Callable

from mrtpp.core import registry
from mrtpp.harness.config import BenchConfig, Group, SolverEntry, load_config, validate_grid
from mrtpp.experiments.grid import make_row, pending_jobs, solver_label
from mrtpp.store.results import CoordinatorLock, ResultsStore
from mrtpp.store.best_known import BestKnown, offer_to_registry, registry_path, registry_with
from mrtpp.core.errors import InputError
from mrtpp.sources.scenario import parse_spec
from mrtpp.core.solver import declared, solvers_with_role


def default_improvers() -> tuple[str, ...]:
    """The registered solvers that declare the ``improver`` role (:data:`mrtpp.core.solver.ROLES`): the
    strongest anytime searches."""
    return solvers_with_role("improver")


def improvement_config(config: BenchConfig, solvers: tuple[str, ...], budget_s: float) -> BenchConfig:
    """``config`` with the improvers, their budget and a failure limit that leaves the budget room.

    Raises
    ------
    InputError
        A solver is not an anytime search (it has no budget to spend).
    """
    for name in solvers:
        if not declared(registry.task_solver(name), "anytime"):
            raise InputError(f"solver '{name}' is not an anytime search; best-known improve runs budgeted searches")
    return replace(config, solvers=tuple(SolverEntry(name, name) for name in solvers), budget_s=budget_s,
                   time_limit_s=max(budget_s * 1.5, budget_s + 10.0))


def improvement_grid(spec: str, *, trials: int, budget_s: float, seeds: int, solvers: tuple[str, ...] | None = None,
                     map_spec: str | None = None, planner: str | None = None) -> BenchConfig:
    """``mrtpp best-known improve SPEC``: the draws of ``mrtpp bench SPEC`` (its scenario, map and planner
    unless given), the improvers (``solvers``; ``None``: :func:`default_improvers`) and their budget, validated.

    Raises
    ------
    InputError
        ``trials`` or ``seeds`` below 1, a budget that is not positive, or a grid :func:`improvement_config`
        or :func:`~mrtpp.harness.config.validate_grid` rejects.
    """
    if trials < 1 or seeds < 1 or not budget_s > 0:
        raise InputError("--trials and --solver-seeds must be at least 1 and --budget positive")
    name = parse_spec(spec).name
    base = replace(load_config("bench"), name=f"best-known-{name}", groups=(Group.of("", instances=[name]),),
                   trials=trials, **{k: v for k, v in {"map": map_spec, "planner": planner}.items() if v is not None})
    config = improvement_config(base, default_improvers() if solvers is None else tuple(solvers), budget_s)
    validate_grid(config)
    return config


def draw_lines(config: BenchConfig, merged: dict[str, BestKnown], before: dict[str, BestKnown]) -> list[str]:
    """One line per draw of the improvement grid ``config`` in ``merged``: its best-known now, and before."""
    name = config.groups[0].names()[0]
    suffixes = tuple(f":{name}-t{trial}" for trial in range(config.trials))
    lines = []
    for key, entry in sorted(merged.items(), key=lambda item: item[1].instance):
        if entry.instance.endswith(suffixes):
            old = before.get(key)
            was = f"{old.max_distance_m:.1f} m" if old else "none"
            lines.append(f"{entry.instance}: {entry.max_distance_m:.1f} m by {entry.solver} (was {was})")
    return lines


def improve(config: BenchConfig, store: ResultsStore, executor, *, seeds: int, workers: int,
            cache_dir: Path | None, on_start: Callable[[int], None] | None = None,
            on_result: Callable[[str, str, int, float | None, bool], None] | None = None) -> int:
    """Run every improver on every draw with solver seeds ``0..seeds-1``; return how many bests improved.

    ``on_result(instance, solver, seed, largest_m or None, improved)`` follows every finished solve.
    """
    draws = pending_jobs(config, set(), cache_dir=cache_dir, workers=workers)
    jobs = [replace(job, solver_seed=seed) for job in draws for seed in range(seeds)]
    if on_start:
        on_start(len(jobs))
    improved = 0

    def finished(job, outcome) -> None:
        nonlocal improved
        row = make_row(job, outcome, config)
        better = False
        if row["status"] == "ok":
            label = f"{solver_label(job.entry, job.settings)} seed {job.solver_seed}"
            better = store.offer_best(BestKnown(job.problem_hash, job.instance_label, row["max_distance_m"],
                                                row["routes"], label, row["finished_at"]))
            improved += better
        if on_result:
            largest_m = row["max_distance_m"] if row["status"] == "ok" else None
            on_result(job.instance_label, job.entry.label, job.solver_seed, largest_m, better)

    executor.run(jobs, config, finished)
    return improved


def improve_registry(config: BenchConfig, results_dir: str | Path, executor, *, seeds: int, workers: int,
                     best_known_file: str | Path | None = None, on_start: Callable[[int], None] | None = None,
                     on_result: Callable[[str, str, int, float | None, bool], None] | None = None) -> list[str]:
    """``mrtpp best-known improve``: :func:`improve` on the locked store of ``results_dir``, its best-knowns
    then merged into the registry; the lines to show (:func:`draw_lines`, then the count)."""
    results_dir = Path(results_dir)
    with CoordinatorLock(results_dir), ResultsStore(results_dir) as store:
        before = registry_with(store.best_known(), best_known_file)
        improved = improve(config, store, executor, seeds=seeds, workers=workers, cache_dir=results_dir / "cache",
                           on_start=on_start, on_result=on_result)
        merged = offer_to_registry(store.best_known(), best_known_file)
    return draw_lines(config, merged, before) + [
        f"{improved} best-known solution(s) improved; registry {registry_path(best_known_file)}"]
