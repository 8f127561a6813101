"""How long a grid will take, printed before ``mrtpp reproduce`` starts.

A pending run is expected to take what the same solver took in runs already stored, on the same
instance or else on the stored instance nearest in size (scaled linearly by the number of tasks);
without any, its search budget for the anytime baselines, or the paper's Table I mean for the paper's
methods (a conservative guide: several of our implementations are much faster), or else its time limit.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from mrtpp.core import registry
from mrtpp.sources import paper_figures
from mrtpp.harness.config import BenchConfig, RunKey
from mrtpp.sources.scenario import is_spec, spec_size
from mrtpp.core.solver import declared


def estimate_seconds(config: BenchConfig, rows: list[dict],
                     redo: Callable[[dict], bool] = lambda row: False) -> tuple[float, float, int]:
    """(likely, worst-case, number of runs) still to do in ``config``, in solver seconds.

    A stored row for which ``redo`` holds (``--retry-failed``, ``--retry-shared``) is to do again.
    """
    stored = {RunKey.of(r) for r in rows if not redo(r)}
    seen: dict[tuple[str, str], list[float]] = {}
    for r in rows:
        if r["solve_time_s"] is not None:
            seen.setdefault((r["instance"], r["solver"]), []).append(r["solve_time_s"])
    likely = worst = 0.0
    pending = 0
    budgeted = {entry.label: declared(registry.task_solver(entry.name), "anytime") for entry in config.solvers}
    cells = config.cells()
    for cell in (cell for entry in config.solvers for cell in cells if cell.entry is entry):  # solver by solver
        if cell.key in stored:
            continue
        stored.add(cell.key)  # an instance listed in two groups is run once
        pending += 1
        worst += config.time_limit_s
        likely += min(config.time_limit_s, _guess(cell.entry, cell.instance, seen, budgeted[cell.entry.label], config))
    return likely, worst, pending


def _size(spec: str) -> np.ndarray:
    return np.array(spec_size(spec), dtype=float)


def _guess(entry, spec: str, seen: dict, budgeted: bool, config: BenchConfig) -> float:
    if not is_spec(spec):  # a problem file: its own budget if it has one, else the limit
        return float(entry.settings.get("budget_s", config.budget_s)) if budgeted else config.time_limit_s
    mine = [instance for instance, label in seen if label == entry.label and is_spec(instance)]
    if mine:
        nearest = min(mine, key=lambda instance: float(np.abs(_size(instance) - _size(spec)).sum()))
        scale = 1.0 if budgeted else _size(spec)[0] / _size(nearest)[0]  # linear in the tasks
        return scale * float(np.median(seen[(nearest, entry.label)]))
    if budgeted:
        return float(entry.settings.get("budget_s", config.budget_s))
    paper_s = paper_figures.table1_mean_time_s(spec, entry.name)  # Table I (first group for T200R50)
    if paper_s is not None:
        return paper_s
    return config.time_limit_s
