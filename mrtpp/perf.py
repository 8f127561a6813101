"""Solve-time regression checks (``mrtpp perf``): medians, calibrated ratios, fixed quality figures.

Machines here are shared and noisy, so absolute times are not compared. Every metric is also divided by
the median time of a fixed calibration workload measured in the same process, interleaved with the
metrics (so a slow phase of the machine slows both). ``--check`` fails when a calibrated metric is more
than ``tolerance`` worse than the baseline (metrics marked ``checked: false``, such as the harness
overhead, whose time goes mostly to process start-up and disk writes, are reported only), or when a quality figure of a deterministic run changed: speed
may drift, results must not. A metric found too slow is measured once more first, and the faster of the
two measurements is checked.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

import numpy as np
from numba import njit

from mrtpp.errors import InputError

PERF_FORMAT = "mrtpp-perf/1"
DEFAULT_TOLERANCE = 0.30


@njit(cache=True)
def _calibration_kernel(n_steps: int) -> float:
    """A fixed mix of float arithmetic, branches and dependent memory reads (like the planners' loops)."""
    size = 1 << 14
    table = np.empty(size)
    for k in range(size):
        table[k] = (k * 2654435761 % 1000003) / 1000003.0
    acc = 0.0
    index = 1
    for step in range(n_steps):
        value = table[index]
        if value > 0.5:
            acc += math.sqrt(value) * 1.000001
        else:
            acc -= value * value
        index = (index * 1103515245 + 12345 + step) & (size - 1)
    return acc


def calibration_s() -> float:
    """One timing of the calibration workload in seconds (about 10 ms)."""
    begin = time.perf_counter()
    _calibration_kernel(4_000_000)
    return time.perf_counter() - begin


@dataclass
class Metric:
    """Repeated timings of one workload, each paired with a calibration timing taken next to it."""

    name: str
    unit: str
    samples_s: list[float] = field(default_factory=list)
    calibrations_s: list[float] = field(default_factory=list)
    per: int = 1  # operations per sample: the metric is seconds per operation
    checked: bool = True  # compared by ``check``; False: reported only

    def to_dict(self) -> dict:
        """Median raw time per operation and the median of the per-repetition calibrated ratios."""
        samples = np.asarray(self.samples_s) / self.per
        ratios = samples / np.asarray(self.calibrations_s)
        scale = {"s": 1.0, "ms": 1e3}[self.unit]
        return {"raw": float(np.median(samples)) * scale, "unit": self.unit, "calibrated": float(np.median(ratios)),
                "repetitions": len(samples), "spread_pct": _spread_pct(samples),
                "calibrated_spread_pct": _spread_pct(ratios), "checked": self.checked}


def _spread_pct(samples: list[float]) -> float:
    """Interquartile range as a percentage of the median."""
    q1, q2, q3 = np.percentile(samples, [25, 50, 75])
    return float(100.0 * (q3 - q1) / q2) if q2 > 0 else 0.0


def measure(metric: Metric, work: Callable[[], object], repetitions: int) -> None:
    """Time ``work`` (``metric.per`` operations) ``repetitions`` times, each paired with a calibration run
    taken right before or right after it (alternating), so both see the same state of the machine."""
    for rep in range(repetitions):
        if rep % 2 == 0:
            metric.calibrations_s.append(calibration_s())
        begin = time.perf_counter()
        work()
        metric.samples_s.append(time.perf_counter() - begin)
        if rep % 2 == 1:
            metric.calibrations_s.append(calibration_s())


def slower(current: dict, baseline: dict, tolerance: float = DEFAULT_TOLERANCE) -> list[str]:
    """The checked metrics of ``current`` more than ``tolerance`` slower than ``baseline`` (calibrated)."""
    names = []
    for name, base in baseline.get("metrics", {}).items():
        now = current.get("metrics", {}).get(name)
        if base.get("checked", True) and now is not None and now["calibrated"] / base["calibrated"] > 1.0 + tolerance:
            names.append(name)
    return names


def confirm_slowdowns(current: dict, baseline: dict, remeasure: Callable[[set[str]], dict],
                      tolerance: float = DEFAULT_TOLERANCE) -> dict:
    """``current`` with every metric :func:`slower` found measured once more, keeping the faster of the two.

    A slow phase of a shared machine can outlast one metric's repetitions, calibration notwithstanding
    (a 4 s matrix build measured 34% slow, then 8% fast, with no change in between); a real regression
    is slow both times. ``remeasure(names)`` returns a :func:`run_perf` result for those metrics.
    """
    suspects = slower(current, baseline, tolerance)
    if not suspects:
        return current
    again = remeasure(set(suspects))["metrics"]
    metrics = dict(current["metrics"])
    for name in suspects:
        faster = min(metrics[name], again[name], key=lambda metric: metric["calibrated"])
        metrics[name] = dict(faster, measurements=2)
    return dict(current, metrics=metrics)


def check(current: dict, baseline: dict, tolerance: float = DEFAULT_TOLERANCE) -> list[str]:
    """Every regression of ``current`` against ``baseline``, one line each (empty = pass)."""
    problems = []
    too_slow = set(slower(current, baseline, tolerance))
    for name, base in baseline.get("metrics", {}).items():
        if not base.get("checked", True):
            continue
        now = current.get("metrics", {}).get(name)
        if now is None:
            problems.append(f"{name}: missing from this run")
            continue
        ratio = now["calibrated"] / base["calibrated"]
        if name in too_slow:
            problems.append(f"{name}: {100 * (ratio - 1):.0f}% slower than the baseline after calibration "
                            f"({now['raw']:.4g} {now['unit']} now, {base['raw']:.4g} {base['unit']} then)")
    for name, base in baseline.get("quality", {}).items():
        now = current.get("quality", {}).get(name)
        if now is None:
            problems.append(f"{name}: quality figure missing from this run")
        elif not math.isclose(now, base, rel_tol=1e-9, abs_tol=1e-6):
            problems.append(f"{name}: quality figure changed from {base!r} to {now!r}")
    return problems


def load_perf(path: str | Path) -> dict:
    """Read a perf JSON file written by :func:`run_perf`."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise InputError(f"{path}: cannot read perf results ({err})") from None
    if not isinstance(data, dict) or data.get("format") != PERF_FORMAT:
        raise InputError(f"{path}: not a {PERF_FORMAT} file")
    return data


def run_perf(quick: bool, progress: Callable[[str], None] | None = None, only: set[str] | None = None) -> dict:
    """Measure every metric (or those named in ``only``); ``quick`` uses fewer repetitions (about a minute)."""
    from mrtpp.bench.runner import machine, versions
    from mrtpp.perf_workloads import workloads

    say = progress or (lambda text: None)
    metrics, quality = {}, {}
    _calibration_kernel(1000)
    for load in workloads():
        if only is not None and load.name not in only:
            continue
        say(load.name)
        load.prepare()
        metric = Metric(load.name, load.unit, per=load.per, checked=load.checked)
        if load.warm_up:
            load.run()
        measure(metric, load.run, load.quick_reps if quick else load.full_reps)
        metrics[load.name] = metric.to_dict()
        quality.update(load.quality())
    return {"format": PERF_FORMAT, "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "quick": quick, "machine": machine(), "versions": versions(), "metrics": metrics, "quality": quality}
