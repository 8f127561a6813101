"""A grid over instance families: each group's draws come from its family, are keyed by family, and the
report says how far apart the solvers are."""

import csv
import sqlite3

import numpy as np
import pytest

from mrtpp.harness.config import config_from_dict, config_to_dict, load_config
from mrtpp.experiments.grid import pending_jobs
from mrtpp.core.errors import InputError
from mrtpp.sources.families import draw_family, family_seed
from mrtpp.maps import load_map
from cli_runner import mrtpp

GRID = """kind = "grid"
name = "fam"
trials = 1
time_limit_s = 60
budget_s = 1
[[groups]]
name = "paper"
instances = ["T20R4"]
[[groups]]
name = "central"
family = "central-depot"
instances = ["T20R4"]
[[groups]]
name = "few"
family = "few-robots"
instances = ["T40R2"]
[[solvers]]
name = "auction"
[[solvers]]
name = "auction-ls"
settings = { iterations = 20 }
"""


def test_each_group_draws_from_its_family_with_the_familys_limits(tmp_path):
    path = tmp_path / "fam.toml"
    path.write_text(GRID)
    config = load_config(path)
    assert config.group_instances() == {"paper": ["T20R4"], "central": ["central-depot-T20R4"],
                                        "few": ["few-robots-T40R2"]}
    assert config_from_dict(config_to_dict(config)) == config
    assert "family" not in config_to_dict(config)["groups"][0]  # a paper grid is stored as before families
    jobs = {job.instance: job for job in pending_jobs(config, set(), cache_dir=tmp_path / "cache", workers=1)
            if job.entry.label == "auction"}
    pmap = load_map("large")
    central = draw_family(pmap, "central-depot", "T20R4", family_seed("large", "central-depot", "T20R4", 0),
                          max_tasks=15, max_distance_m=15000.0)
    assert np.array_equal(jobs["central-depot-T20R4"].problem.robots, central.instance.robots)
    few = jobs["few-robots-T40R2"].problem
    assert (few.max_tasks == 40).all() and np.isinf(few.max_distance).all()  # lifted, or 2 x 15 < 40
    assert jobs["T20R4"].problem_hash != jobs["central-depot-T20R4"].problem_hash


def test_a_family_grid_runs_and_reports_the_spread(tmp_path):
    path = tmp_path / "fam.toml"
    path.write_text(GRID)
    results = tmp_path / "results"
    run = mrtpp("reproduce", path, "--results", results, "--workers", 1, "--best-known", tmp_path / "bk.json")
    assert run.returncode == 0, run.stderr
    with sqlite3.connect(results / "runs.sqlite") as db:
        names = sorted({name for (name,) in db.execute("SELECT instance FROM runs")})
    assert names == ["T20R4", "central-depot-T20R4", "few-robots-T40R2"]
    spread = list(csv.DictReader((results / "fam-spread.csv").open()))
    assert [row["instance"] for row in spread] == ["T20R4", "central-depot-T20R4", "few-robots-T40R2"]
    for row in spread:
        assert float(row["spread_pct"]) >= 0 and float(row["best_known_over_lb_pct"]) >= -1e-9
        assert row["best_solver"] in ("auction", "auction-ls")
    assert "| few | few-robots-T40R2 |" in (results / "fam-spread.md").read_text()


def test_bad_families_are_input_errors(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(GRID.replace('family = "central-depot"', 'family = "mystery"'))
    with pytest.raises(InputError, match="unknown family 'mystery'"):
        load_config(path)
