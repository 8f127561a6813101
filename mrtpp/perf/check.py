"""Solve-time regression checks (``mrtpp perf``): the working tree against a revision, timed side by side.

Stored times do not carry from one machine to another, and not even their ratios to a fixed
calibration loop: on a CPU that ran every workload 2.4 to 3.4 times faster than the machine of a
stored baseline, such a loop sped up by much less, and the check failed six metrics of unchanged code.
So nothing timed is stored. A baseline file (``mrtpp-perf-baseline/1``) names a revision and the
quality figures of its workloads; ``--check`` extracts that revision from git and times its workloads
and the working tree's in one run on one machine (:mod:`mrtpp.perf.workers`, repetitions interleaved).
A metric's figure is the median over repetitions of the ratio working tree / revision; the check fails
when it exceeds ``1 + tolerance``, or when a quality figure (path lengths on fixed pairs, the largest
route of each deterministic solve) differs from the file's: speed may drift, results must not. A
metric found too slow is measured once more and judged on both measurements pooled: pairing already
cancels most of a slow phase of a shared machine, and a regression is slow both times.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

import numpy as np

from mrtpp.core.errors import InputError
from mrtpp.perf.workers import Samples

PERF_FORMAT = "mrtpp-perf/2"
BASELINE_FORMAT = "mrtpp-perf-baseline/1"
DEFAULT_TOLERANCE = 0.30
TESTED, BASELINE = "working tree", "baseline"
_SCALE = {"s": 1.0, "ms": 1e3}


@dataclass(frozen=True)
class Baseline:
    """What a baseline file holds: the revision to time beside the working tree, and its quality figures."""

    revision: str
    quality: dict[str, float]
    created: str = ""


def load_baseline(path: str | Path) -> Baseline:
    """Read a ``mrtpp-perf-baseline/1`` file.

    Raises
    ------
    InputError
        One line naming the file and what is wrong with it.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(f"{path}: cannot read the perf baseline ({err})") from None
    if not isinstance(data, dict) or data.get("format") != BASELINE_FORMAT:
        found = data.get("format") if isinstance(data, dict) else None
        raise InputError(f"{path}: expected format '{BASELINE_FORMAT}', found {found!r}"
                         + ("; write one with `make perf-baseline`" if found else ""))
    if not isinstance(data.get("revision"), str) or not isinstance(data.get("quality"), dict):
        raise InputError(f"{path}: expected 'revision' (a commit id) and 'quality' (name: figure)")
    return Baseline(data["revision"], data["quality"], str(data.get("created", "")))


def save_baseline(path: str | Path, baseline: Baseline) -> Path:
    """Write ``baseline`` as ``mrtpp-perf-baseline/1``; return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"format": BASELINE_FORMAT, "revision": baseline.revision,
                                "created": baseline.created, "quality": dict(sorted(baseline.quality.items()))},
                               indent=1) + "\n")
    return path


def _spread_pct(values: np.ndarray) -> float:
    """Interquartile range as a percentage of the median."""
    q1, q2, q3 = np.percentile(values, [25, 50, 75])
    return float(100.0 * (q3 - q1) / q2) if q2 > 0 else 0.0


def summarise(samples: Samples) -> dict:
    """Medians per tree (in the metric's unit) and, with both trees, the median paired ratio and its spread."""
    scale = _SCALE[samples.unit]
    entry = {"unit": samples.unit, "checked": samples.checked,
             "repetitions": len(next(iter(samples.seconds.values()))),
             "median": {label: float(np.median(values)) * scale for label, values in samples.seconds.items()}}
    if TESTED in samples.seconds and BASELINE in samples.seconds:
        ratios = np.asarray(samples.seconds[TESTED]) / np.asarray(samples.seconds[BASELINE])
        entry.update(ratio=float(np.median(ratios)), ratio_spread_pct=_spread_pct(ratios))
    return entry


def result_document(metrics: dict[str, dict], quality: dict[str, float], quick: bool, trees: dict[str, dict],
                    provenance: dict) -> dict:
    """The ``mrtpp-perf/2`` document ``--out`` writes: metrics, the working tree's quality, trees, provenance."""
    return {"format": PERF_FORMAT, "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "quick": quick, **provenance, "trees": trees, "metrics": metrics, "quality": quality}


def slower(metrics: dict[str, dict], tolerance: float = DEFAULT_TOLERANCE) -> list[str]:
    """The checked metrics whose paired ratio exceeds ``1 + tolerance``."""
    return [name for name, entry in metrics.items()
            if entry["checked"] and "ratio" in entry and entry["ratio"] > 1.0 + tolerance]


def confirm_slowdowns(samples: dict[str, Samples], remeasure: Callable[[set[str]], dict[str, Samples]],
                      tolerance: float = DEFAULT_TOLERANCE) -> dict[str, dict]:
    """Summaries of ``samples``, every metric :func:`slower` found measured once more and judged on both.

    ``remeasure(names)`` returns new :class:`Samples` of those metrics; a suspect's summary is that of
    its two measurements pooled (twice the paired repetitions), so one unlucky phase of the machine
    weighs half as much, and a real regression shows in both.
    """
    metrics = {name: summarise(entry) for name, entry in samples.items()}
    suspects = slower(metrics, tolerance)
    if not suspects:
        return metrics
    again = remeasure(set(suspects))
    for name in suspects:
        pooled = Samples(name, samples[name].unit, samples[name].checked,
                         {label: seconds + again[name].seconds.get(label, [])
                          for label, seconds in samples[name].seconds.items()}, samples[name].quality)
        metrics[name] = dict(summarise(pooled), measurements=2)
    return metrics


def check(metrics: dict[str, dict], quality: dict[str, float], expected_quality: dict[str, float],
          baseline_only: list[str] = (), tolerance: float = DEFAULT_TOLERANCE, revision: str = "") -> list[str]:
    """Every regression of the working tree, one line each (empty = pass).

    ``quality`` holds the working tree's figures, ``expected_quality`` the baseline's; ``baseline_only``
    names the metrics the revision has and the working tree lacks.
    """
    against = f"revision {revision[:12]}" if revision else "the baseline"
    problems = []
    for name in slower(metrics, tolerance):
        entry = metrics[name]
        now, then = entry["median"][TESTED], entry["median"][BASELINE]
        problems.append(f"{name}: {100 * (entry['ratio'] - 1):.0f}% slower than {against} timed beside it "
                        f"({now:.4g} {entry['unit']} against {then:.4g} {entry['unit']}, median of "
                        f"{entry['repetitions']} paired repetitions)")
    problems += [f"{name}: in {against} but not in the working tree" for name in baseline_only]
    for name, figure in expected_quality.items():
        now = quality.get(name)
        if now is None:
            problems.append(f"{name}: quality figure missing from the working tree")
        elif not _same_figure(now, figure):
            problems.append(f"{name}: quality figure changed from {figure!r} to {now!r}")
    return problems


def _same_figure(now, figure) -> bool:
    """Numbers equal to rounding, digests (strings, as the large workloads' routes) equal exactly."""
    if isinstance(now, str) or isinstance(figure, str):
        return now == figure
    return math.isclose(now, figure, rel_tol=1e-9, abs_tol=1e-6)
