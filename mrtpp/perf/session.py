"""One ``mrtpp perf`` run: which trees to time, the measurement, the second look, the verdict.

Three kinds of run: the working tree alone (medians only); ``--check FILE``, the working tree beside the
revision a baseline file names, quality figures against the file's; ``--against REV``, beside any
revision of the history, quality figures against that revision's own, measured in the same run.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import mrtpp
from mrtpp.core.errors import InputError
from mrtpp.perf import large as large_workloads, revisions
from mrtpp.perf.check import (BASELINE, DEFAULT_TOLERANCE, TESTED, Baseline, check, confirm_slowdowns,
                              result_document, save_baseline, summarise)
from mrtpp.perf.workers import Samples, check_trees, measure
from mrtpp.core.provenance import machine, versions


@dataclass
class PerfRun:
    """A finished run: the ``mrtpp-perf/2`` document, the regressions (empty = pass) and notes to show.

    ``revision`` is the commit judged against (None: nothing judged); ``side_by_side`` says whether its
    workloads were timed in this run.
    """

    document: dict
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    revision: str | None = None
    side_by_side: bool = False

    def write(self, path: str | Path) -> Path:
        """The document as a JSON file (its folder made if needed)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.document, indent=1))
        return path

    def table(self) -> tuple[list[str], list[list[str]]]:
        """``(columns, rows)`` of the end-of-run table: medians per tree and, side by side, the paired ratio
        and its spread; every cell text."""
        columns = ["metric", TESTED] + ([BASELINE, "ratio", "ratio IQR %"] if self.side_by_side else []) + ["reps"]
        rows = []
        for name, metric in self.document["metrics"].items():
            median = metric["median"]
            cells = [name + ("" if metric["checked"] else " (not checked)"), f"{median[TESTED]:.4g} {metric['unit']}"]
            if self.side_by_side and "ratio" in metric:
                cells += [f"{median[BASELINE]:.4g} {metric['unit']}", f"{metric['ratio']:.2f}",
                          f"{metric['ratio_spread_pct']:.1f}"]
            elif self.side_by_side:
                cells += ["new", "", ""]
            cells.append(f"{metric['repetitions']}{' (2nd look)' if metric.get('measurements') == 2 else ''}")
            rows.append(cells)
        return columns, rows

    def verdict(self, tolerance: float) -> str:
        """The line of a passing check against :attr:`revision`: metrics within ``tolerance``, quality figures."""
        metrics, quality = self.document["metrics"], self.document["quality"]
        timed = sum(1 for metric in metrics.values() if metric["checked"] and "ratio" in metric)
        speed = f"{timed} metrics within {100 * tolerance:.0f}%" if self.side_by_side else "timings not compared"
        return f"perf check against revision {self.revision[:12]}: pass ({speed}, {len(quality)} quality figures)"


def check_options(tolerance: float, save_baseline: str | Path | None, check_file: str | Path | None,
                  against: str | None) -> None:
    """``mrtpp perf``'s options: a positive tolerance, and ``--save-baseline`` alone.

    Raises
    ------
    InputError
        A tolerance that is not positive, or ``--save-baseline`` with ``--check`` or ``--against``.
    """
    if not tolerance > 0:
        raise InputError(f"--tolerance {tolerance:g}: expected a positive fraction (0.30 = 30%)")
    if save_baseline is not None and (check_file or against):
        raise InputError("--save-baseline measures HEAD alone; give it without --check and --against")


def _quality(samples: dict, label: str) -> dict[str, float]:
    figures: dict[str, float] = {}
    for entry in samples.values():
        figures.update(entry.quality.get(label, {}))
    return figures


def run_perf(quick: bool, *, baseline: Baseline | None = None, against: str | None = None,
             tolerance: float = DEFAULT_TOLERANCE, progress: Callable[[str], None] | None = None,
             large: bool = False) -> PerfRun:
    """Time the working tree, beside ``baseline.revision`` or ``against`` when given (not both).

    ``large``: the workloads of :mod:`mrtpp.perf.large` instead of the regular ones, in every tree (not
    with a baseline file, whose quality figures are the regular workloads').

    Raises
    ------
    InputError
        No git checkout or history for a comparison, or a revision without perf workloads.
    """
    if baseline is not None and against is not None:
        raise InputError("give --check or --against, not both")
    if baseline is not None and large:
        raise InputError("--large goes with --against REV or alone, not with --check (a baseline file holds "
                         "the regular workloads' quality figures)")
    workloads_file = Path(large_workloads.__file__) if large else None
    say = progress or (lambda text: None)
    revision = baseline.revision if baseline is not None else against
    if baseline is not None:
        try:
            revisions.resolve(revisions.checkout_root(), baseline.revision)
        except revisions.HistoryUnavailable as err:
            return _quality_only(quick, baseline, str(err), say)
    if revision is None:
        tested_root = Path(mrtpp.__file__).resolve().parents[1]
        trees = {TESTED: tested_root}
        described = {TESTED: {"path": str(tested_root)}}
    else:
        tested_root = revisions.checkout_root()
        commit = revisions.resolve(tested_root, revision)
        say(f"extracting revision {commit[:12]}")
        trees = {TESTED: tested_root, BASELINE: revisions.extract(tested_root, commit)}
        described = {TESTED: {"path": str(tested_root), "head": revisions.resolve(tested_root, "HEAD"),
                              "code_committed": revisions.code_is_committed(tested_root)},
                     BASELINE: {"revision": commit, "path": str(trees[BASELINE])}}
    check_trees(trees)
    measured = measure(trees, quick, progress=say, workloads_file=workloads_file)
    samples = measured.samples
    quality = _quality(samples, TESTED)
    provenance = {"machine": machine(), "versions": versions()}
    if revision is None:
        metrics = {name: summarise(entry) for name, entry in samples.items()}
        return PerfRun(result_document(metrics, quality, quick, described, provenance))

    def remeasure(names: set[str]) -> dict[str, Samples]:
        say(f"measuring again: {', '.join(sorted(names))}")
        return measure(trees, quick, only=names, progress=say, workloads_file=workloads_file).samples

    metrics = confirm_slowdowns(samples, remeasure, tolerance)
    revision_quality = _quality(samples, BASELINE)
    expected = baseline.quality if baseline is not None else revision_quality
    notes = []
    if baseline is not None:
        differing = sorted(name for name, figure in baseline.quality.items()
                           if name in revision_quality and revision_quality[name] != figure)
        if differing:
            notes.append(f"revision {commit[:12]} itself now gives other quality figures than the baseline file "
                         f"({', '.join(differing)}): the environment changes results")
    baseline_only = sorted(set(measured.offered[BASELINE]) - set(measured.offered[TESTED]))
    problems = check(metrics, quality, expected, baseline_only, tolerance, commit)
    document = result_document(metrics, quality, quick, described, provenance)
    document["baseline_quality"] = revision_quality
    return PerfRun(document, problems, notes, revision=commit, side_by_side=True)


def _quality_only(quick: bool, baseline: Baseline, reason: str, say: Callable[[str], None]) -> PerfRun:
    """Without the baseline's revision at hand: the working tree alone, its quality figures checked."""
    alone = run_perf(quick, progress=say)
    problems = check({}, alone.document["quality"], baseline.quality)
    note = f"{reason}: timings not compared, only the quality figures (against the baseline file)"
    return PerfRun(alone.document, problems, [note], revision=baseline.revision)


def inflation_report(progress: Callable[[str], None] | None = None) -> list[str]:
    """``mrtpp perf --inflation``: the T200R20 perf problem (:func:`mrtpp.perf.workloads.perf_problem`) solved
    alone and beside a busy search (:func:`mrtpp.experiments.inflation.measure_inflation`); one line per solver."""
    from mrtpp.experiments.inflation import inflation_lines, measure_inflation
    from mrtpp.perf.workloads import perf_problem

    problem = perf_problem()
    return inflation_lines(measure_inflation(problem, progress=progress))


def save_current_baseline(path: str | Path, quick: bool = True,
                          progress: Callable[[str], None] | None = None) -> tuple[Path, Baseline]:
    """Write a baseline naming ``HEAD`` with the quality figures of its workloads, measured now.

    Raises
    ------
    InputError
        When the code in the working tree differs from ``HEAD`` (the file would name other code).
    """
    root = revisions.checkout_root()
    if not revisions.code_is_committed(root):
        raise InputError(f"{root}: {', '.join(revisions.CODE_PATHS)} differ from HEAD; commit first, so the "
                         "baseline names the code it measured")
    head = revisions.resolve(root, "HEAD")
    finished = run_perf(quick, progress=progress)
    baseline = Baseline(head, finished.document["quality"], finished.document["created"])
    return save_baseline(path, baseline), baseline
