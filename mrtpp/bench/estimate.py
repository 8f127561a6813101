"""How long a grid will take, printed before ``mrtpp reproduce`` starts.

A pending run is expected to take what the same solver took in runs already stored, on the same
instance or else on the stored instance nearest in size (scaled linearly by the number of tasks);
without any, its search budget for the anytime baselines, or the paper's Table I mean for the paper's
methods (a conservative guide: several of our implementations are much faster), or else its time limit.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from mrtpp import registry
from mrtpp.bench.config import BenchConfig

# Table I of the paper: mean solve time [s] per instance for (ortools, lkh3, milp-lkh3, cbba, lrca, auction).
_PAPER_TIME_S = {
    "T200R20": (51.83, 14.46, 0.22, 601.7, 0.28, 0.14), "T200R30": (53.07, 20.50, 0.30, 602.8, 0.30, 0.19),
    "T200R40": (57.80, 30.93, 0.37, 604.3, 0.35, 0.25), "T200R50": (60.77, 37.57, 0.42, 606.0, 0.41, 0.31),
    "T200R60": (65.73, 41.50, 0.45, 607.9, 0.49, 0.40), "T200R70": (68.76, 53.28, 0.57, 609.7, 0.59, 0.50),
    "T200R80": (73.75, 74.90, 0.58, 613.7, 0.69, 0.64), "T200R90": (76.19, 83.86, 0.64, 613.9, 0.82, 0.72),
    "T200R100": (66.83, 143.8, 0.70, 612.6, 0.95, 0.89), "T100R50": (17.86, 8.78, 0.28, 602.7, 0.16, 0.14),
    "T150R50": (37.45, 23.69, 0.33, 607.0, 0.27, 0.22), "T250R50": (87.15, 41.17, 0.50, 605.2, 0.58, 0.42),
    "T300R50": (116.4, 67.79, 0.60, 608.5, 0.79, 0.54), "T350R50": (153.2, 150.8, 0.66, 609.5, 1.04, 0.66),
    "T400R50": (194.3, 181.4, 0.79, 612.8, 1.35, 0.81), "T450R50": (287.2, 283.2, 0.95, 616.6, 1.75, 1.00),
    "T500R50": (277.8, 516.4, 1.00, 613.1, 2.13, 1.18),
}
_PAPER_SOLVERS = ("ortools", "lkh3", "milp-lkh3", "cbba", "lrca", "auction")


def estimate_seconds(config: BenchConfig, rows: list[dict],
                     redo: Callable[[dict], bool] = lambda row: False) -> tuple[float, float, int]:
    """(likely, worst-case, number of runs) still to do in ``config``, in solver seconds.

    A stored row for which ``redo`` holds (``--retry-failed``, ``--retry-shared``) is to do again.
    """
    stored = {(r["instance"], r["trial"], r["solver"], r["config_hash"]) for r in rows if not redo(r)}
    seen: dict[tuple[str, str], list[float]] = {}
    for r in rows:
        if r["solve_time_s"] is not None:
            seen.setdefault((r["instance"], r["solver"]), []).append(r["solve_time_s"])
    likely = worst = 0.0
    pending = 0
    for entry in config.solvers:
        config_hash = config.config_hash(entry)
        budgeted = getattr(registry.task_solver(entry.name), "anytime", False)
        for spec in dict.fromkeys(spec for group in config.groups for spec in group.instances):  # each once
            for trial in range(config.trials):
                if (spec, trial, entry.label, config_hash) in stored:
                    continue
                pending += 1
                worst += config.time_limit_s
                likely += min(config.time_limit_s, _guess(entry, spec, seen, budgeted, config))
    return likely, worst, pending


def _size(spec: str) -> np.ndarray:
    tasks, robots = spec[1:].split("R")
    return np.array([float(tasks), float(robots)])


def _guess(entry, spec: str, seen: dict, budgeted: bool, config: BenchConfig) -> float:
    mine = [instance for instance, label in seen if label == entry.label]
    if mine:
        nearest = min(mine, key=lambda instance: float(np.abs(_size(instance) - _size(spec)).sum()))
        scale = 1.0 if budgeted else _size(spec)[0] / _size(nearest)[0]  # linear in the tasks
        return scale * float(np.median(seen[(nearest, entry.label)]))
    if budgeted:
        return float(entry.settings.get("budget_s", config.budget_s))
    if entry.name in _PAPER_SOLVERS and spec in _PAPER_TIME_S:
        return _PAPER_TIME_S[spec][_PAPER_SOLVERS.index(entry.name)]
    return config.time_limit_s
