"""The regression check of `mrtpp perf` on synthetic numbers (the real workloads run in `make test`'s check)."""

from mrtpp.perf import check, confirm_slowdowns


def _result(ms: float, largest_m: float = 12345.678) -> dict:
    return {"metrics": {"auction_T200R20": {"raw": ms, "unit": "ms", "calibrated": ms / 10.0}},
            "quality": {"auction_T200R20_largest_m": largest_m}}


def test_fifty_percent_slowdown_fails():
    problems = check(_result(15.0), _result(10.0))
    assert len(problems) == 1 and "auction_T200R20" in problems[0] and "50% slower" in problems[0]


def test_ten_percent_slowdown_passes():
    assert check(_result(11.0), _result(10.0)) == []


def test_faster_passes():
    assert check(_result(5.0), _result(10.0)) == []


def test_changed_quality_figure_fails_even_when_fast():
    problems = check(_result(9.0, largest_m=12345.679), _result(10.0))
    assert problems == ["auction_T200R20_largest_m: quality figure changed from 12345.678 to 12345.679"]


def test_missing_metric_fails():
    current = {"metrics": {}, "quality": {"auction_T200R20_largest_m": 12345.678}}
    assert check(current, _result(10.0)) == ["auction_T200R20: missing from this run"]


def test_tolerance_is_a_parameter():
    assert check(_result(12.0), _result(10.0), tolerance=0.1) != []
    assert check(_result(12.0), _result(10.0), tolerance=0.3) == []


def test_metrics_reported_only_are_not_checked():
    slow = {"metrics": {"harness": {"raw": 50.0, "unit": "ms", "calibrated": 5.0, "checked": False}}, "quality": {}}
    fast = {"metrics": {"harness": {"raw": 10.0, "unit": "ms", "calibrated": 1.0, "checked": False}}, "quality": {}}
    assert check(slow, fast) == []


def test_a_slowdown_measured_again_counts_only_if_it_shows_again():
    asked = []

    def remeasure(names, ms):
        asked.append(names)
        return _result(ms)

    fleeting = confirm_slowdowns(_result(15.0), _result(10.0), lambda names: remeasure(names, 9.0))
    assert asked == [{"auction_T200R20"}] and check(fleeting, _result(10.0)) == []
    assert fleeting["metrics"]["auction_T200R20"]["raw"] == 9.0
    assert fleeting["metrics"]["auction_T200R20"]["measurements"] == 2
    lasting = confirm_slowdowns(_result(15.0), _result(10.0), lambda names: remeasure(names, 16.0))
    problems = check(lasting, _result(10.0))
    assert len(problems) == 1 and "50% slower" in problems[0]


def test_nothing_is_measured_again_when_every_metric_is_within_tolerance():
    def remeasure(names):
        raise AssertionError(f"measured again: {names}")

    current = _result(11.0)
    assert confirm_slowdowns(current, _result(10.0), remeasure) is current
