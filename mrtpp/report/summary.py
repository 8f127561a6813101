"""The summary a grid run ends with (``mrtpp bench``, ``mrtpp reproduce GRID``), from stored rows only.

A table of text cells, one row per instance and solver (means and spreads over the trials, as
:func:`mrtpp.report.tables.summarise` gives them), and the grid's totals of timeouts, crashes and
infeasible answers. Nothing here draws: the command line renders the cells.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from mrtpp.harness.config import BenchConfig, grid_rows
from mrtpp.store.results import ResultsStore
from mrtpp.store.best_known import BestKnown, offer_to_registry, reference_lengths, registry_published
from mrtpp.report.build import build_report
from mrtpp.report.tables import summarise

COLUMNS = ("instance", "solver", "n", "time (s)", "largest (km)", "LB (km)", "gap %", "BK (km)", "gap BK %", "fail",
           "infeas")


@dataclass
class GridSummary:
    """The end-of-run table (:data:`COLUMNS`, every cell text) and the grid's totals."""

    title: str
    columns: tuple[str, ...]
    rows: list[list[str]]
    timeouts: int
    crashes: int
    infeasible: int

    def totals_line(self) -> str:
        """``in the grid: ...``: the timeouts, crashes and infeasible answers of every stored run."""
        return (f"in the grid: {self.timeouts} timeouts (scored as the paper scores them), {self.crashes} crashes, "
                f"{self.infeasible} infeasible solutions")


def grid_summary(name: str, config: BenchConfig, rows: list[dict], reference_m: dict[str, float]) -> GridSummary:
    """The summary of grid ``name`` (``config``) over the store's ``rows``, gaps to the best-known (or
    published) lengths ``reference_m`` by problem hash (:func:`mrtpp.store.best_known.reference_lengths`)."""
    table = summarise(grid_rows(config, rows), [e.label for e in config.solvers], config.group_instances(),
                      reference_m)
    cells = [[r.instance, r.solver, str(r.trials), f"{r.time_s_mean:.3g} ± {r.time_s_std:.2g}",
              f"{r.dist_km_mean:.2f} ± {r.dist_km_std:.2f}", f"{r.lb_km_mean:.2f}", f"{r.gap_pct_mean:.2f}",
              f"{r.best_known_km:.2f}", f"{r.gap_best_known_pct_mean:.2f}", str(r.timeouts + r.crashes),
              str(r.infeasible)] for r in table.itertuples()]

    def total(column: str) -> int:
        return int(table[column].sum()) if not table.empty else 0

    return GridSummary(f"{name}: largest route and solve time (mean ± std over trials)", COLUMNS, cells,
                       total("timeouts"), total("crashes"), total("infeasible"))


def finish_grid(name: str, config: BenchConfig, store: ResultsStore, results_dir: str | Path,
                best_known_file: str | Path | None = None) -> tuple[list[Path], GridSummary, dict[str, BestKnown]]:
    """After a run, on its open store: ``(written, summary, best_known)``.

    The store's best-knowns are offered to the registry (:func:`mrtpp.store.best_known.offer_to_registry`),
    the grid's report is rebuilt with the merge (:func:`mrtpp.report.build.build_report`, the files
    written), and :func:`grid_summary` is taken over every stored row.
    """
    rows = store.rows()
    known = offer_to_registry(store.best_known(), best_known_file)
    published = registry_published(best_known_file)
    written = build_report(name, config, rows, results_dir, best_known=known, published=published)
    return written, grid_summary(name, config, rows, reference_lengths(known, published)), known
