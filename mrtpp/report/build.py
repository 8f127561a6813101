"""Rebuild every table and plot of a grid from the results store (``mrtpp report``)."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from mrtpp.harness.config import BenchConfig, RunKey, config_from_dict, grid_rows  # grid_rows is the grid's
from mrtpp.harness.routes import RoutePicture, picture_run
from mrtpp.store.results import ResultsStore
from mrtpp.store.best_known import (BestKnown, Published, attribution_line, load_best_known, merge, offer_to_registry,
                              reference_lengths, registry_path)
from mrtpp.core.errors import InputError
from mrtpp.core.files import output_path
from mrtpp.maps import load_map
from mrtpp.report.plots import plot_groups, plot_routes, plot_tradeoff
from mrtpp.report.published import write_vs_published
from mrtpp.report.spread import write_spread
from mrtpp.sources.base import declared
from mrtpp.report.tables import summarise, write_tables
from mrtpp.report.vs_paper import write_table1_vs_paper


def provenance(config: BenchConfig, rows: list[dict], name: str | None = None) -> str:
    """Markdown lines naming the grid (``name``, as stored; else ``config.name``), its settings and the
    machines and versions its runs ran on."""
    machines = {(m.get("processor") or m.get("machine", "?"), m.get("cpus")) for m in (r["machine"] for r in rows)}
    versions = {tuple(sorted(r["versions"].items())) for r in rows}
    lines = [f"Grid `{name or config.name}`: map `{config.map}`, cost matrices by `{config.planner}`, {config.trials} "
             f"trial(s), failure limit {config.time_limit_s:g} s (scored {config.penalty_m / 1000:g} km), "
             f"anytime budget {config.budget_s:g} s, {config.max_tasks} tasks and "
             f"{config.max_distance_m / 1000:g} km per robot."]
    lines += [f"Machine: {cpu}, {cpus} cores." for cpu, cpus in sorted(machines, key=str)]
    at_once = Counter(r.get("concurrent_solves") for r in rows)
    if at_once:
        lines.append("Solves at a time: " + ", ".join(
            f"{'unknown' if k is None else k} in {n} run(s)" for k, n in sorted(at_once.items(), key=str))
            + " (more than one shares the cores and inflates solve times).")
    lines += ["Versions: " + ", ".join(f"{k} {v}" for k, v in items) + "." for items in sorted(versions)]
    return "\n\n".join(lines) + "\n"


def best_known_attribution(rows: list[dict], best_known: dict[str, BestKnown]) -> str:
    """The sentence naming who found the best-known solutions of the draws of ``rows`` (one grid's).

    Also says on how many of those draws a feasible run of the grid itself reaches the best-known.
    """
    draws = {r["problem_hash"] for r in rows if r.get("problem_hash")}
    reached = {r["problem_hash"] for r in rows if r.get("problem_hash") in best_known and r["status"] == "ok"
               and r["max_distance_m"] <= best_known[r["problem_hash"]].max_distance_m * (1 + 1e-12)}
    return attribution_line(best_known, draws, reached=len(reached))


def build_report(name: str, config: BenchConfig, rows: list[dict], results_dir: str | Path,
                 best_known_m: dict[str, float] | None = None,
                 best_known: dict[str, BestKnown] | None = None,
                 published: dict[str, Published] | None = None, notes: list[str] | None = None) -> list[Path]:
    """Write ``<name>.csv``, ``<name>.md`` and ``<name>.png`` under ``results_dir``; return the paths.

    Also ``<name>-tradeoff.png`` (time against largest route), ``<name>-routes.png`` (from the route picture
    stored in ``<results_dir>/runs.sqlite``, :func:`plot_instance_routes`; ``notes`` gets one line when
    there is none) and, for a grid with
    any of Table I's instances, ``<name>-vs-paper.csv`` and ``.md`` (:mod:`mrtpp.report.vs_paper`); for a
    grid over instance families, ``<name>-spread.csv`` and ``.md`` (:mod:`mrtpp.report.spread`). Every
    file name is :func:`mrtpp.core.files.output_path` of ``name``.

    ``best_known`` is the best-known table the gaps are taken from (the registry merged with the store,
    :func:`mrtpp.store.best_known.offer_to_registry`); the markdown then names who found them
    (:func:`best_known_attribution`). ``best_known_m`` instead maps problem hashes to best-known largest
    routes (metres) for the gap columns only. With ``published`` values (the registry's), the gap to the
    best-known is to the shorter of the two (:func:`mrtpp.store.best_known.reference_lengths`), and
    ``<name>-vs-published.csv`` and ``.md`` set the runs beside them (:mod:`mrtpp.report.published`).
    """
    results_dir = Path(results_dir)
    mine = grid_rows(config, rows)
    if best_known is not None:
        best_known_m = reference_lengths(best_known, published or {})
    table = summarise(mine, [entry.label for entry in config.solvers], config.group_instances(), best_known_m)
    footer = provenance(config, mine, name)
    if best_known is not None:
        footer = best_known_attribution(mine, best_known) + "\n\n" + footer
    written = list(write_tables(table, results_dir, name, footer))
    if not table.empty:
        written.append(plot_groups(table, output_path(results_dir, name, ".png"), name))
        written.append(plot_tradeoff(table, output_path(results_dir, name, "-tradeoff.png"), name))
        written += write_table1_vs_paper(table, results_dir, name)
        if any(declared(source, "spread_report") for group in config.groups for source in group.sources):
            written += write_spread(table, results_dir, name)
        order = [instance for names in config.group_instances().values() for instance in names]
        written += write_vs_published(mine, published or {}, results_dir, name,
                                      [entry.label for entry in config.solvers], list(dict.fromkeys(order)))
        picture = plot_instance_routes(config, mine, output_path(results_dir, name, "-routes.png"), results_dir, notes)
        if picture is not None:
            written.append(picture)
    return written


def plot_instance_routes(config: BenchConfig, rows: list[dict], out_png: Path, results_dir: str | Path,
                         notes: list[str] | None = None) -> Path | None:
    """Fig. 4 style picture of the run :func:`mrtpp.harness.routes.picture_run` chooses among ``rows``.

    Drawn from stored data only: the run's routes, and its depots, tasks and leg paths as the store of
    ``results_dir`` holds them (:mod:`mrtpp.store.pictures`); nothing is drawn or planned anew. ``None``
    when the grid has no run to show, or when the store holds no picture of it: then one line saying so
    goes to ``notes``.
    """
    run = picture_run(config, rows)
    if run is None:
        return None
    picture = stored_route_picture(results_dir, run.key)
    if picture is None:
        if notes is not None:
            notes.append(f"{out_png.name} not drawn: the store holds no paths of its run ({run.key.instance} trial "
                         f"{run.key.trial}, {run.key.solver}); `mrtpp store upgrade --results {results_dir}` plans "
                         "them")
        return None
    chosen = run.row
    title = (f"{chosen['instance']} trial {chosen['trial']}: {chosen['solver']}, largest route "
             f"{chosen['max_distance_m'] / 1000:.2f} km ({chosen['status']})")
    return plot_routes(load_map(config.map), picture.robots, picture.tasks, chosen["routes"], picture.legs, out_png,
                       title)


def stored_route_picture(results_dir: str | Path, key: RunKey) -> RoutePicture | None:
    """The route picture of run ``key`` in ``<results_dir>/runs.sqlite``; ``None`` without one (or a store)."""
    if not (Path(results_dir) / "runs.sqlite").exists():
        return None
    with ResultsStore(results_dir) as store:
        return store.route_picture(key)


def read_store(results_dir: str | Path, hint: str = "") -> tuple[dict[str, dict], list[dict], dict[str, BestKnown]]:
    """``(grids, rows, best_known)`` of ``<results_dir>/runs.sqlite``: every stored grid, run and best-known.

    Raises
    ------
    InputError
        There is no store (the message ends with ``hint``), or it cannot be read.
    """
    results_dir = Path(results_dir)
    if not (results_dir / "runs.sqlite").exists():
        raise InputError(f"{results_dir}: no runs.sqlite here{hint}")
    with ResultsStore(results_dir) as store:
        return store.grids(), store.rows(), store.best_known()


def report_store(results_dir: str | Path, best_known_file: str | Path | None = None
                 ) -> tuple[dict[str, dict], list[dict], dict[str, BestKnown], str]:
    """``mrtpp report``, first step: the store read, its best-knowns offered to the registry, one line saying so.

    Returns ``(grids, rows, best_known, line)``; ``best_known`` is the registry merged with the store's
    table (:func:`mrtpp.store.best_known.offer_to_registry`, which writes the merge back).
    """
    results_dir = Path(results_dir)
    grids, rows, stored_best = read_store(results_dir, "; run `mrtpp bench` first")
    known = offer_to_registry(stored_best, best_known_file)
    line = (f"{results_dir / 'runs.sqlite'}: {len(grids)} grid(s), {len(rows)} stored runs; {len(stored_best)} "
            f"best-known solutions stored, {len(known)} in {registry_path(best_known_file)}")
    return grids, rows, known, line


def rebuild_grid(name: str, data: dict, rows: list[dict], results_dir: str | Path,
                 best_known: dict[str, BestKnown], published: dict[str, Published] | None = None) -> str:
    """Rebuild stored grid ``name`` (stored config ``data``) with :func:`build_report`; one line on what it
    wrote, then one per picture it could not draw from the store."""
    config = config_from_dict(data)
    notes: list[str] = []
    written = build_report(name, config, rows, results_dir, best_known=best_known, published=published, notes=notes)
    line = (f"{name}: {len(grid_rows(config, rows))} runs; map {config.map}, {config.planner}, limit "
            f"{config.time_limit_s:g} s, budget {config.budget_s:g} s -> " + ", ".join(str(p) for p in written))
    return "\n".join([line, *(f"{name}: {note}" for note in notes)])


def attribution_lines(best_known_file: str | Path | None = None, results_dir: str | Path | None = None) -> list[str]:
    """``mrtpp best-known show``: who found the registry's best-knowns, then one line per grid of ``results_dir``.

    With ``results_dir`` the registry is merged with that store's table, as ``mrtpp report`` would use
    it; nothing is written.
    """
    path = registry_path(best_known_file)
    known = load_best_known(path)
    grids, rows = {}, []
    if results_dir is not None:
        grids, rows, stored = read_store(results_dir)
        known = merge(known, stored)
    lines = [f"{path}: " + attribution_line(known, known, what="its")]
    for name, data in sorted(grids.items()):
        lines.append(f"{name}: " + best_known_attribution(grid_rows(config_from_dict(data), rows), known))
    return lines
