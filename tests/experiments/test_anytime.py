"""`mrtpp reproduce anytime` on a tiny grid: every solve isolated, recorded once, tabled and plotted."""

import pandas as pd

from mrtpp.experiments.anytime import RECORD_KEYS, load_anytime, run_anytime, solve_records
from mrtpp.store.results import ResultsStore
from mrtpp.report.anytime import anytime_table, budget_table, write_anytime

GRID = """
name = "anytime-tiny"
map = "large"
trials = 1
time_limit_s = 20
grace_s = 5
budget_s = 1

[[groups]]
instances = ["T10R2"]

[[solvers]]
name = "auction"
"""


def tiny_config(tmp_path):
    (tmp_path / "grid.toml").write_text(GRID)
    (tmp_path / "anytime.toml").write_text(
        f'grid = "{tmp_path / "grid.toml"}"\ninstances = ["T10R2"]\nbudgets_s = [0.2]\nseeds = [0, 1]\n'
        'anytime = ["ortools-minmax", "lkh3-minmax"]\nbeside = ["auction", "not-registered"]\n')
    return load_anytime(tmp_path / "anytime.toml")


def test_tiny_anytime_grid_runs_records_and_reports(tmp_path):
    config = tiny_config(tmp_path)
    assert config.beside == ("auction",)
    store = ResultsStore(tmp_path)
    records = store.study_records("anytime", RECORD_KEYS)
    run_anytime(config, records, workers=1, cache_dir=tmp_path / "cache")
    solves = solve_records(records, config)
    assert sorted((r["solver"], r["budget_s"], r["seed"]) for r in solves) == [
        ("auction", None, 0), ("lkh3-minmax", 0.2, 0), ("lkh3-minmax", 0.2, 1),
        ("ortools-minmax", 0.2, 0), ("ortools-minmax", 0.2, 1)]
    assert all(r["status"] == "ok" and r["max_distance_m"] >= r["lower_bound_m"] for r in solves)

    store.close()
    with ResultsStore(tmp_path) as again:  # a second run reads the store and redoes nothing
        run_anytime(config, again.study_records("anytime", RECORD_KEYS), workers=1, cache_dir=tmp_path / "cache")
        assert len(solve_records(again.study_records("anytime", RECORD_KEYS), config)) == 5

    provenance = records.find(kind="provenance", study="anytime")
    csv, md, png = write_anytime(tmp_path / "out", solves, provenance, "mrtpp reproduce anytime")
    assert len(pd.read_csv(csv)) == 5 and png.stat().st_size > 0
    text = md.read_text()
    assert "mrtpp reproduce anytime" in text and "| T10R2 | `lkh3-minmax` | 0.2 | 2 |" in text


def test_sources_mix_draws_and_problem_files_and_the_gap_is_to_the_reference(tmp_path):
    (tmp_path / "grid.toml").write_text(GRID)
    (tmp_path / "anytime.toml").write_text(
        f'budgets_s = [0.2]\nseeds = [0]\nanytime = ["ortools-minmax"]\nbeside = ["auction"]\n'
        f'[[sources]]\ngrid = "{tmp_path / "grid.toml"}"\ninstances = ["T10R2"]\n'
        f'[[sources]]\ngrid = "literature"\ninstances = ["mtsp51_3"]\n')
    config = load_anytime(tmp_path / "anytime.toml")
    assert config.instances == ("T10R2", "mtsp51_3")
    with ResultsStore(tmp_path) as store:
        records = store.study_records("anytime", RECORD_KEYS)
        run_anytime(config, records, workers=1, cache_dir=tmp_path / "cache")
        solves = solve_records(records, config)
    assert sorted((r["grid"], r["instance"], r["solver"]) for r in solves) == [
        ("anytime-tiny", "T10R2", "auction"), ("anytime-tiny", "T10R2", "ortools-minmax"),
        ("literature", "mtsp51_3", "auction"), ("literature", "mtsp51_3", "ortools-minmax")]
    assert all(r["status"] == "ok" and r["problem_hash"] for r in solves)
    published = {r["problem_hash"]: 159.57 for r in solves if r["instance"] == "mtsp51_3"}
    table = anytime_table(solves, published)
    literature = table[table["instance"] == "mtsp51_3"]
    assert (literature["reference_m"] == 159.57).all()
    assert (literature["gap_ref_pct_median"] >= 0).all()
    tiny = table[table["instance"] == "T10R2"]  # no reference known: the best run of the study is the reference
    assert tiny["reference_m"].iloc[0] == min(r["max_distance_m"] for r in solves if r["instance"] == "T10R2")
    assert "| mtsp51_3 | `ortools-minmax` |" in budget_table(table)


def test_an_instance_the_grid_does_not_have_is_named(tmp_path):
    import pytest

    from mrtpp.core.errors import InputError

    (tmp_path / "anytime.toml").write_text(
        'budgets_s = [1]\nseeds = [0]\nanytime = ["ortools-minmax"]\n'
        '[[sources]]\ngrid = "literature"\ninstances = ["mtsp52_3"]\n')
    with pytest.raises(InputError, match="instance 'mtsp52_3' of source 1 is not in grid 'literature'"):
        load_anytime(tmp_path / "anytime.toml")
