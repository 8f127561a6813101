"""The studies that are not grids keep their records in the results store: typed keys, resume, upgrade."""

import json

import pytest

from mrtpp.experiments.anytime import RECORD_KEYS
from mrtpp.store.records import StudyInfo, record_key
from mrtpp.store.results import ResultsStore
from mrtpp.store.upgrade import upgrade_folder
from mrtpp.core.errors import InputError
from mrtpp.studies.common import rebuild_studies


class _Ui:
    def note(self, text): pass

    def say(self, text): pass


def _solve(instance, solver, budget, seed, length_m):
    return {"kind": "solve", "study": "anytime", "instance": instance, "solver": solver, "budget_s": budget,
            "seed": seed, "config_hash": "d52982a8895eea0f", "status": "ok", "solve_time_s": 0.5,
            "max_distance_m": length_m, "lower_bound_m": 100.0, "violations": [], "error": None,
            "stopped_by": None, "load": [1.0, 1.0, 1.0], "finished_at": "2026-01-01T00:00:00+00:00"}


RECORDS = [
    {"kind": "provenance", "study": "anytime", "machine": {"processor": "cpu", "cpus": 2}, "versions": {},
     "workers": 1, "time_limit_s": 600.0, "load_start": [1.0, 1.0, 1.0]},
    _solve("T200R20", "auction", None, 0, 120.0),
    _solve("T200R20", "lkh3-minmax", 1.0, 0, float("nan")),
    _solve("T200R20", "lkh3-minmax", 1.0, 1, 110.0),
]


def test_keys_name_the_fields_the_study_declares_for_each_kind():
    assert record_key(RECORDS[1], RECORD_KEYS) != record_key(RECORDS[2], RECORD_KEYS) != record_key(RECORDS[3],
                                                                                                  RECORD_KEYS)
    assert json.loads(record_key(RECORDS[0], RECORD_KEYS)) == ["anytime"]
    assert json.loads(record_key(RECORDS[1], RECORD_KEYS)) == ["anytime", "T200R20", "auction", None, None, 0,
                                                               "d52982a8895eea0f"]  # the stored keys' layout
    with pytest.raises(ValueError):
        record_key({"kind": "mystery"}, RECORD_KEYS)


def test_records_are_committed_at_once_resumed_in_order_and_replaced_by_key(tmp_path):
    with ResultsStore(tmp_path) as store:
        records = store.study_records("anytime", RECORD_KEYS)
        for record in RECORDS:
            records.add(record)
        records.add({**RECORDS[1], "max_distance_m": 119.0})  # same key: replaces
    with ResultsStore(tmp_path) as store:
        items = store.study_records("anytime").items
        assert store.study_records("other").items == []
    assert [r["kind"] for r in items] == ["provenance", "solve", "solve", "solve"]
    assert items[-1]["max_distance_m"] == 119.0 and items[-1]["solver"] == "auction"
    assert items[1]["max_distance_m"] != items[1]["max_distance_m"]  # NaN kept


def test_a_grid_only_store_is_not_touched_by_reading_its_studies(tmp_path):
    ResultsStore(tmp_path).close()
    before = (tmp_path / "runs.sqlite").read_bytes()
    with ResultsStore(tmp_path) as store:
        assert store.studies() == {}
    assert (tmp_path / "runs.sqlite").read_bytes() == before


def test_upgrade_moves_a_jsonl_into_the_store_and_the_report_is_the_same(tmp_path):
    from mrtpp.experiments.anytime import load_anytime, solve_records
    from mrtpp.report.anytime import write_anytime

    old = tmp_path / "old"
    old.mkdir()
    (old / "anytime.jsonl").write_text("".join(json.dumps(r) + "\n" for r in RECORDS))
    (old / "anytime.md").write_text("# Quality against time\n\nCommand: `mrtpp reproduce anytime --workers 1`\n\n"
                                    "How this run went: alone on the machine.\n")
    config = load_anytime("anytime")
    written = write_anytime(tmp_path / "before", [r for r in RECORDS if r["kind"] == "solve"], RECORDS[0],
                            "mrtpp reproduce anytime --workers 1")
    lines = upgrade_folder(old)
    assert len(lines) == 1 and "4 records" in lines[0] and not (old / "anytime.jsonl").exists()
    with ResultsStore(old) as store:
        info = store.studies()["anytime"]
        assert info == StudyInfo("anytime", "anytime", "anytime", "mrtpp reproduce anytime --workers 1",
                                 ("How this run went: alone on the machine.",))
        assert [json.dumps(r) for r in store.study_records("anytime").items] == [json.dumps(r) for r in RECORDS]
        assert len(solve_records(store.study_records("anytime"), config)) == 3
        rebuilt = rebuild_studies(store, old, _Ui())
    assert rebuilt[0].startswith("anytime (anytime): 4 records")
    for path in written:
        if path.suffix != ".png":
            assert (old / path.name).read_text() == path.read_text(), path.name
    with pytest.raises(InputError, match="nothing to convert"):
        upgrade_folder(old)


def test_upgrade_refuses_a_jsonl_of_no_study_and_a_bad_line(tmp_path):
    (tmp_path / "mystery.jsonl").write_text(json.dumps(RECORDS[0]) + "\n")
    with pytest.raises(InputError, match="mystery.jsonl: no scenario 'mystery'"):
        upgrade_folder(tmp_path)
    (tmp_path / "mystery.jsonl").unlink()
    (tmp_path / "anytime.jsonl").write_text(json.dumps(RECORDS[0]) + "\nnot json\n")
    with pytest.raises(InputError, match="anytime.jsonl: line 2 is not a study record"):
        upgrade_folder(tmp_path)
    assert (tmp_path / "anytime.jsonl").exists()
    with ResultsStore(tmp_path) as store:
        assert store.study_records("anytime").items == []  # the one transaction was rolled back
