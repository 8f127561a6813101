"""Published values: a grid over the literature's files offers them to the registry, and the reports
measure every run against them (gap to the best-known = to the shorter of ours and the published)."""

import csv
import json

import pytest

from mrtpp.harness.config import load_config
from mrtpp.store.published import grid_published
from mrtpp.store.best_known import (BestKnown, Published, load_best_known, load_published, offer_to_registry,
                              reference_lengths)
from mrtpp.core.data import SCENARIO_DIR
from mrtpp.core.errors import InputError
from mrtpp.sources.formats import read_problem
from cli_runner import mrtpp

LITERATURE = SCENARIO_DIR / "literature"


def scenario(tmp_path, files, published_file=LITERATURE / "best-published.csv", read=""):
    path = tmp_path / "lit.toml"
    path.write_text('kind = "grid"\nname = "lit"\ntrials = 1\ntime_limit_s = 30\nbudget_s = 1\n'
                    f'[[groups]]\nname = "mTSP"\nproblems = {json.dumps([str(f) for f in files])}\n{read}'
                    f'published = {{ file = "{published_file}", source = "a paper, 2024" }}\n'
                    '[[solvers]]\nname = "auction"\n[[solvers]]\nname = "auction-ls"\n'
                    'settings = { iterations = 100 }\n')
    return path


def test_the_literature_scenario_lists_the_twelve_instances_with_their_published_values():
    config = load_config("literature")
    [names] = config.group_instances().values()
    assert names[:3] == ["mtsp51_3", "mtsp51_5", "mtsp51_10"] and len(names) == 12
    published = grid_published(config)
    with (LITERATURE / "best-published.csv").open() as handle:
        expected = {float(row["best_published"]) for row in csv.DictReader(handle)}
    assert len(published) == 12 and {p.max_distance_m for p in published.values()} == expected
    assert {p.instance for p in published.values()} >= {"mtsp51-m3", "mtsp150-m30"}


def test_a_grid_run_offers_the_published_values_and_reports_against_them(tmp_path):
    files = [LITERATURE / "mtsp51_3.txt", LITERATURE / "mtsp51_10.txt"]
    results, known = tmp_path / "results", tmp_path / "bk.json"
    run = mrtpp("reproduce", scenario(tmp_path, files), "--results", results, "--workers", 1, "--best-known", known)
    assert run.returncode == 0, run.stderr
    published = load_published(known)
    assert sorted(p.max_distance_m for p in published.values()) == [112.07, 159.57]
    assert all(p.source == "a paper, 2024" and p.rounding == 0.005 for p in published.values())
    ours = load_best_known(known)
    assert len(ours) == 2 and all(entry.routes for entry in ours.values())
    text = (results / "lit-vs-published.md").read_text()
    assert "| mtsp51_3 | 159.57 |" in text and "Published values: a paper, 2024." in text
    table = list(csv.DictReader((results / "lit-vs-published.csv").open()))
    for row in table:
        gap = 100 * (float(row["largest_mean"]) / float(row["published"]) - 1)
        assert float(row["gap_published_pct_mean"]) == pytest.approx(gap, abs=1e-3)
        assert int(row["ahead_of_published"]) == (float(row["largest_mean"]) < float(row["published"]) - 0.005)
    report = mrtpp("report", "--results", results, "--best-known", known)
    assert report.returncode == 0 and (results / "lit-vs-published.md").read_text() == text
    assert load_published(known) == published  # a report keeps the published values


def test_a_run_is_ahead_of_a_published_value_only_beyond_its_rounding():
    value = Published("a", "A", 6358.49, "p", 0.005)
    assert not value.beaten_by(6358.4862) and value.beaten_by(6358.48)


def test_reference_lengths_take_the_shorter_and_the_registry_keeps_both_kinds(tmp_path):
    ours = {"a": BestKnown("a", "A", 10.0, [[0]], "auction", "t"), "b": BestKnown("b", "B", 5.0, [[0]], "x", "t")}
    published = {"a": Published("a", "A", 9.0, "p"), "b": Published("b", "B", 6.0, "p"),
                 "c": Published("c", "C", 3.0, "p")}
    assert reference_lengths(ours, published) == {"a": 9.0, "b": 5.0, "c": 3.0}
    path = tmp_path / "bk.json"
    offer_to_registry(ours, path, published)
    assert load_best_known(path) == ours and load_published(path) == published
    offer_to_registry({}, path)
    assert load_published(path) == published


def test_bad_published_files_are_input_errors(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("file,best_published\nmtsp51_3.txt,not-a-number\n")
    with pytest.raises(InputError, match="bad.csv: line 2"):
        grid_published(load_config(scenario(tmp_path, [LITERATURE / "mtsp51_3.txt"], bad)))
    with pytest.raises(InputError, match="no published-values file"):
        load_config(scenario(tmp_path, [LITERATURE / "mtsp51_3.txt"], tmp_path / "none.csv"))
    with pytest.raises(InputError, match="'read' takes"):
        load_config(scenario(tmp_path, [LITERATURE / "mtsp51_3.txt"], read="read = { colour = 1 }\n"))


def test_a_tsplib_file_is_a_problem_source_with_the_groups_read_options(tmp_path):
    from repo_paths import REPO

    tsp = REPO / "tests" / "data" / "formats" / "euc5.tsp"
    path = tmp_path / "tsp.toml"
    path.write_text('kind = "grid"\nname = "tsp"\ntrials = 1\ntime_limit_s = 30\nbudget_s = 1\n'
                    f'[[groups]]\nname = "g"\nproblems = ["{tsp}"]\nread = {{ robots = 2 }}\n'
                    '[[solvers]]\nname = "auction"\n')
    config = load_config(path)
    source = config.groups[0].sources[0]
    problem = read_problem(source.paths[0], source.read)
    assert problem.n_robots == 2 and problem.n_tasks == 4
    run = mrtpp("reproduce", path, "--results", tmp_path / "r", "--workers", 1, "--best-known", tmp_path / "bk.json")
    assert run.returncode == 0, run.stderr
    assert "runs: 1 new" in run.stdout
