"""Instance sources: a grid over problem files runs, resumes and reports as a grid of random draws does."""

from __future__ import annotations

import json
import shutil
import sqlite3

import pytest

from mrtpp.harness.config import load_config, validate_grid
from mrtpp.core.errors import InputError
from repo_paths import REPO
from cli_runner import mrtpp

AUCTION = REPO / "tests" / "data" / "auction"


def scenario(tmp_path, problems) -> object:
    path = tmp_path / "files.toml"
    path.write_text('kind = "grid"\nname = "files"\ntrials = 2\ntime_limit_s = 60\nbudget_s = 1\n'
                    f'[[groups]]\nname = "files"\nproblems = {json.dumps(problems)}\n'
                    '[[solvers]]\nname = "auction"\n[[solvers]]\nname = "lrca"\n')
    return path


def test_a_grid_over_two_problem_files_runs_resumes_and_reports_through_the_cli(tmp_path):
    problems = tmp_path / "problems"
    problems.mkdir()
    shutil.copy(AUCTION / "T200R20-s1-exact.json", problems)
    shutil.copy(AUCTION / "T30R5-s2-exact.json", tmp_path)
    path = scenario(tmp_path, ["T30R5-s2-exact.json", "problems/"])  # a file and a folder, beside the scenario
    results, known = tmp_path / "results", tmp_path / "best-known.json"
    args = ("reproduce", path, "--results", results, "--workers", 1, "--best-known", known)
    first = mrtpp(*args)
    assert first.returncode == 0, first.stderr
    assert "runs: 4 new, 0 already stored" in first.stdout
    with sqlite3.connect(results / "runs.sqlite") as db:
        keys = sorted(db.execute("SELECT instance, trial, solver, status FROM runs"))
    assert keys == [(name, 0, solver, "ok") for name in ("T200R20-s1-exact", "T30R5-s2-exact")
                    for solver in ("auction", "lrca")]
    again = mrtpp(*args)
    assert again.returncode == 0 and "runs: 0 new, 4 already stored" in again.stdout
    table = (results / "files.md").read_text()
    assert "T200R20-s1-exact" in table and "T30R5-s2-exact" in table
    registry = json.loads(known.read_text())
    assert len(registry["instances"]) == 2  # keyed by content: one best-known per problem
    report = mrtpp("report", "--results", results, "--best-known", known)
    assert report.returncode == 0 and "files" in report.stdout


def test_a_grid_draws_and_reads_side_by_side_and_bad_sources_are_input_errors(tmp_path):
    path = scenario(tmp_path, [str(AUCTION / "T30R5-s2-exact.json")])
    path.write_text(path.read_text().replace('problems = ', 'instances = ["T6R2"]\nproblems = '))
    config = load_config(path)
    validate_grid(config)
    assert config.group_instances() == {"files": ["T6R2", "T30R5-s2-exact"]}
    assert [(c.instance, c.trial) for c in config.cells()][::2] == [("T6R2", 0), ("T6R2", 1), ("T30R5-s2-exact", 0)]
    with pytest.raises(InputError, match="nowhere.json"):
        load_config(scenario(tmp_path, ["nowhere.json"]))
    shutil.copy(AUCTION / "T30R5-s2-exact.json", tmp_path / "T30R5.json")
    with pytest.raises(InputError, match="rename"):
        validate_grid(load_config(scenario(tmp_path, ["T30R5.json"])))
