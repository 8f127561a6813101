"""``mrtpp perf``: the verdict on synthetic numbers, baseline files, revisions from git, and real worker
processes timing two small source trees side by side (the real workloads run in ``make test``'s check)."""

import json
import subprocess
import textwrap
from pathlib import Path

import pytest

from mrtpp.core.errors import InputError
from mrtpp.perf import revisions
from mrtpp.perf.check import (BASELINE, TESTED, Baseline, check, confirm_slowdowns, load_baseline, save_baseline,
                              slower, summarise)
from mrtpp.perf.workers import Samples, WorkerError, check_trees, measure


def _metric(now_ms: float, then_ms: float, checked: bool = True) -> dict:
    return {"unit": "ms", "checked": checked, "repetitions": 9, "median": {TESTED: now_ms, BASELINE: then_ms},
            "ratio": now_ms / then_ms, "ratio_spread_pct": 5.0}


QUALITY = {"auction_T200R20_largest_m": 12345.678}


def test_fifty_percent_slowdown_fails_naming_the_metric_and_both_times():
    problems = check({"auction_T200R20": _metric(15.0, 10.0)}, QUALITY, QUALITY, revision="a" * 40)
    assert len(problems) == 1
    assert problems[0].startswith("auction_T200R20: 50% slower than revision aaaaaaaaaaaa timed beside it")
    assert "15 ms against 10 ms" in problems[0]


def test_ten_percent_slowdown_and_a_speed_up_pass():
    assert check({"a": _metric(11.0, 10.0), "b": _metric(5.0, 10.0)}, QUALITY, QUALITY) == []


def test_tolerance_is_a_parameter():
    metrics = {"a": _metric(12.0, 10.0)}
    assert check(metrics, {}, {}, tolerance=0.1) != [] and check(metrics, {}, {}, tolerance=0.3) == []


def test_a_metric_reported_only_is_not_checked():
    assert check({"harness": _metric(50.0, 10.0, checked=False)}, {}, {}) == []


def test_a_metric_the_working_tree_lacks_fails():
    assert check({}, {}, {}, baseline_only=["lrca_T200R20"]) == [
        "lrca_T200R20: in the baseline but not in the working tree"]


def test_changed_or_missing_quality_figures_fail_even_when_fast():
    metrics = {"auction_T200R20": _metric(9.0, 10.0)}
    assert check(metrics, {"auction_T200R20_largest_m": 12345.679}, QUALITY) == [
        "auction_T200R20_largest_m: quality figure changed from 12345.678 to 12345.679"]
    assert check(metrics, {}, QUALITY) == ["auction_T200R20_largest_m: quality figure missing from the working tree"]


def test_the_ratio_is_the_median_of_the_paired_ratios():
    samples = Samples("m", "ms", True, {TESTED: [2e-3, 3e-3, 10e-3], BASELINE: [1e-3, 2e-3, 10e-3]})
    entry = summarise(samples)
    assert entry["ratio"] == pytest.approx(1.5)
    assert entry["median"] == {TESTED: pytest.approx(3.0), BASELINE: pytest.approx(2.0)}
    assert entry["repetitions"] == 3


def _samples(now_ms: list[float], then_ms: list[float], name: str = "auction_T200R20") -> Samples:
    return Samples(name, "ms", True, {TESTED: [t / 1e3 for t in now_ms], BASELINE: [t / 1e3 for t in then_ms]})


def test_a_slowdown_measured_again_is_judged_on_both_measurements_pooled():
    asked = []

    def remeasure(names, now_ms):
        asked.append(names)
        return {"auction_T200R20": _samples(now_ms, [10.0] * 3)}

    first = {"auction_T200R20": _samples([15.0, 15.0, 15.0], [10.0] * 3)}
    fleeting = confirm_slowdowns(first, lambda names: remeasure(names, [9.0, 9.0, 10.0]))
    assert asked == [{"auction_T200R20"}] and slower(fleeting) == []
    assert fleeting["auction_T200R20"]["measurements"] == 2 and fleeting["auction_T200R20"]["repetitions"] == 6
    lasting = confirm_slowdowns(first, lambda names: remeasure(names, [14.0, 16.0, 15.0]))
    assert slower(lasting) == ["auction_T200R20"] and lasting["auction_T200R20"]["ratio"] == pytest.approx(1.5)


def test_nothing_is_measured_again_when_every_metric_is_within_tolerance():
    def remeasure(names):
        raise AssertionError(f"measured again: {names}")

    metrics = confirm_slowdowns({"a": _samples([11.0, 11.0], [10.0, 10.0], "a")}, remeasure)
    assert metrics["a"]["ratio"] == pytest.approx(1.1) and "measurements" not in metrics["a"]


def test_the_end_of_run_table_and_the_verdict_line(tmp_path):
    from mrtpp.perf.session import PerfRun

    metrics = {"fast": {**_metric(1.0, 2.0), "measurements": 2},
               "new": {"unit": "s", "checked": False, "repetitions": 3, "median": {TESTED: 0.5}}}
    run = PerfRun({"metrics": metrics, "quality": QUALITY}, revision="0123456789abcdef", side_by_side=True)
    columns, rows = run.table()
    assert columns == ["metric", TESTED, BASELINE, "ratio", "ratio IQR %", "reps"]
    assert rows == [["fast", "1 ms", "2 ms", "0.50", "5.0", "9 (2nd look)"],
                    ["new (not checked)", "0.5 s", "new", "", "", "3"]]
    assert run.verdict(0.3) == ("perf check against revision 0123456789ab: pass (1 metrics within 30%, "
                                "1 quality figures)")
    alone = PerfRun({"metrics": {"fast": _metric(1.0, 2.0)}, "quality": {}})
    assert alone.table() == (["metric", TESTED, "reps"], [["fast", "1 ms", "9"]])
    assert json.loads(alone.write(tmp_path / "deep" / "perf.json").read_text()) == alone.document


def test_the_options_are_checked_before_anything_is_timed():
    from mrtpp.perf.session import check_options

    check_options(0.3, None, None, "HEAD~1")
    with pytest.raises(InputError, match="--tolerance 0: expected a positive fraction"):
        check_options(0.0, None, None, None)
    with pytest.raises(InputError, match="--save-baseline measures HEAD alone"):
        check_options(0.3, "baseline.json", None, "HEAD~1")


def test_baseline_file_round_trip_and_clear_errors(tmp_path):
    path = save_baseline(tmp_path / "perf-baseline.json", Baseline("c" * 40, QUALITY, "2026-12-18T00:00:00+00:00"))
    assert load_baseline(path) == Baseline("c" * 40, QUALITY, "2026-12-18T00:00:00+00:00")
    old = tmp_path / "old.json"
    old.write_text(json.dumps({"format": "mrtpp-perf/1", "metrics": {}}))
    with pytest.raises(InputError, match="old.json: expected format 'mrtpp-perf-baseline/1', found 'mrtpp-perf/1'"):
        load_baseline(old)
    broken = tmp_path / "broken.json"
    broken.write_text("{")
    with pytest.raises(InputError, match="broken.json: cannot read the perf baseline"):
        load_baseline(broken)


def _git(root: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(root), *args], check=True, capture_output=True, text=True).stdout.strip()


def _repository(tmp_path: Path) -> tuple[Path, str]:
    root = tmp_path / "repo"
    (root / "mrtpp").mkdir(parents=True)
    (root / "results").mkdir()
    (root / "mrtpp" / "__init__.py").write_text("")
    (root / "results" / "big.sqlite").write_text("not needed to time code")
    _git(root, "init", "-q")
    _git(root, "add", ".")
    _git(root, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "one")
    return root, _git(root, "rev-parse", "HEAD")


def test_a_revision_is_extracted_without_results_and_reused(tmp_path):
    root, head = _repository(tmp_path)
    assert revisions.resolve(root, "HEAD") == head
    tree = revisions.extract(root, head, tmp_path / "cache")
    assert (tree / "mrtpp" / "__init__.py").is_file() and not (tree / "results").exists()
    (tree / "mrtpp" / "compiled-cache").write_text("kept")
    assert revisions.extract(root, head, tmp_path / "cache") == tree and (tree / "mrtpp" / "compiled-cache").exists()


def test_an_unknown_revision_and_uncommitted_code_are_told_apart(tmp_path):
    root, _ = _repository(tmp_path)
    with pytest.raises(InputError, match="revision 'no-such-rev' is not in the history of"):
        revisions.resolve(root, "no-such-rev")
    assert revisions.code_is_committed(root)
    (root / "mrtpp" / "new_module.py").write_text("x = 1\n")
    assert not revisions.code_is_committed(root)


_FAKE_WORKLOADS = '''
import time
from dataclasses import dataclass
from typing import Callable

@dataclass
class Workload:
    name: str
    unit: str
    prepare: Callable
    run: Callable
    quality: Callable
    quick_reps: int
    full_reps: int
    per: int = 1
    warm_up: bool = True
    checked: bool = True

def workloads():
    def run():
        with open({log!r}, "a") as log:
            log.write({tag!r} + "\\n")
        time.sleep({delay_s!r})
    loads = [Workload("sleep", "ms", lambda: None, run, lambda: {{"sleep_figure": {figure!r}}}, 4, 6)]
    if {broken!r}:
        loads.append(Workload("broken", "ms", lambda: 1 / 0, run, dict, 2, 2))
    return loads
'''


def _tree(folder: Path, tag: str, delay_s: float, log: Path, figure: float = 1.0, broken: bool = False,
          old_layout: bool = False) -> Path:
    package = folder / "mrtpp"
    (package / "perf").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    source = textwrap.dedent(_FAKE_WORKLOADS).format(log=str(log), tag=tag, delay_s=delay_s, figure=figure,
                                                     broken=broken)
    if old_layout:
        (package / "perf").rmdir()
        (package / "perf_workloads.py").write_text(source)
    else:
        (package / "perf" / "__init__.py").write_text("")
        (package / "perf" / "workloads.py").write_text(source)
    return folder


def test_two_trees_are_timed_in_turn_and_a_slower_one_is_caught(tmp_path):
    log = tmp_path / "order.log"
    trees = {TESTED: _tree(tmp_path / "new", "new", 0.02, log, figure=2.0),
             BASELINE: _tree(tmp_path / "old", "old", 0.004, log, old_layout=True)}
    check_trees(trees)
    measured = measure(trees, quick=True)
    samples = measured.samples["sleep"]
    assert [len(samples.seconds[label]) for label in (TESTED, BASELINE)] == [4, 4]
    timed = log.read_text().split()[2:]  # after each tree's warm-up run
    assert timed == ["new", "old", "old", "new", "new", "old", "old", "new"]
    assert samples.quality == {TESTED: {"sleep_figure": 2.0}, BASELINE: {"sleep_figure": 1.0}}
    entry = summarise(samples)
    assert slower({"sleep": entry}) == ["sleep"]  # a 5x longer sleep cannot measure within 30%
    assert measured.offered == {TESTED: ["sleep"], BASELINE: ["sleep"]}


def test_a_failing_workload_names_its_tree_and_metric(tmp_path):
    log = tmp_path / "order.log"
    trees = {TESTED: _tree(tmp_path / "new", "new", 0.0, log, broken=True)}
    with pytest.raises(WorkerError, match=r"working tree .*prepare broken failed:(.|\n)*ZeroDivisionError"):
        measure(trees, quick=True)


def test_a_tree_without_workloads_is_refused(tmp_path):
    (tmp_path / "empty" / "mrtpp").mkdir(parents=True)
    with pytest.raises(InputError, match="has no mrtpp/perf/workloads.py"):
        check_trees({BASELINE: tmp_path / "empty"})


def test_the_command_refuses_a_baseline_of_the_old_timed_format_in_one_line(tmp_path):
    from cli_runner import assert_bad_input, mrtpp

    old = tmp_path / "perf-baseline.json"
    old.write_text(json.dumps({"format": "mrtpp-perf/1", "metrics": {}, "quality": {}}))
    assert_bad_input(mrtpp("perf", "--quick", "--check", old, "--out", tmp_path / "perf.json"),
                     "perf-baseline.json: expected format 'mrtpp-perf-baseline/1'")
    assert_bad_input(mrtpp("perf", "--against", "no-such-revision", "--out", tmp_path / "perf.json"),
                     "revision 'no-such-revision' is not in the history")


def test_a_workloads_file_of_the_driver_runs_in_every_tree(tmp_path):
    log = tmp_path / "order.log"
    trees = {TESTED: _tree(tmp_path / "new", "new", 0.0, log), BASELINE: _tree(tmp_path / "old", "old", 0.0, log)}
    driver = tmp_path / "driver.py"
    driver.write_text(textwrap.dedent(_FAKE_WORKLOADS).format(log=str(log), tag="driver", delay_s=0.0, figure=3.0,
                                                              broken=False))
    measured = measure(trees, quick=True, workloads_file=driver)
    assert set(log.read_text().split()) == {"driver"}  # neither tree's own workloads ran
    assert measured.samples["sleep"].quality == {TESTED: {"sleep_figure": 3.0}, BASELINE: {"sleep_figure": 3.0}}


def test_the_large_workloads_are_the_auction_lrca_and_exact_matrices_past_the_papers_sizes():
    from mrtpp.perf import large

    names = [load.name for load in large.workloads()]
    assert names == ["exact_matrix_T2000R200", "exact_matrix_T5000R500", "auction_T1000R100", "auction_T2000R200",
                     "auction_T5000R500", "lrca_T5000R500"]


def test_a_digest_quality_figure_is_compared_exactly():
    assert check({}, {"routes_digest": "ab12"}, {"routes_digest": "ab12"}) == []
    assert check({}, {"routes_digest": "ab13"}, {"routes_digest": "ab12"}) == [
        "routes_digest: quality figure changed from 'ab12' to 'ab13'"]
