"""The example files of docs/formats.md (``examples/``): each read by mrtpp's own reader, each consistent with
the others, and the deterministic ones exactly what ``examples/make_examples.py`` writes."""

import importlib
import re
import json
import math
import shutil

import numpy as np
import pytest

from mrtpp.harness.config import load_config
from mrtpp.store.results import ResultsStore
from mrtpp.store.best_known import load_best_known, problem_digest
from mrtpp.core.bounds import lower_bound_m
from mrtpp.maps import load_map
from mrtpp.planning.cases import load_path_cases
from mrtpp.core.problem import evaluate, load_problem, load_solution
from mrtpp.core.registry import path_planner
from mrtpp.sources.scenario import derive_seed, load_instance
from repo_paths import REPO

EXAMPLES = REPO / "examples"


@pytest.fixture
def make_examples(monkeypatch):
    """``examples/make_examples.py`` as a module."""
    monkeypatch.syspath_prepend(str(EXAMPLES))
    return importlib.import_module("make_examples")


@pytest.fixture
def problem():
    return load_problem(EXAMPLES / "problem.json")


@pytest.fixture
def stored(tmp_path):
    """The example store's rows, read from a copy (opening a store may write its journal beside it)."""
    shutil.copyfile(EXAMPLES / "runs.sqlite", tmp_path / "runs.sqlite")
    with ResultsStore(tmp_path) as store:
        return store.rows(), store.grids(), store.best_known(), store.done_keys()


def same_json(a, b, path="") -> list[str]:
    """Where two parsed JSON values differ, numbers compared to 1e-9 relative (every path, for the message)."""
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return [f"{path}: keys {sorted(a)} != {sorted(b)}"]
        return [d for key in a for d in same_json(a[key], b[key], f"{path}.{key}")]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} items != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in same_json(x, y, f"{path}[{i}]")]
    if isinstance(a, float) or isinstance(b, float):
        return [] if math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12) else [f"{path}: {a} != {b}"]
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


def test_every_example_file_reads_with_its_reader(problem, stored):
    pmap = load_map(EXAMPLES / "map.json")
    assert (pmap.name, pmap.bounds, len(pmap.obstacles)) == ("example", (0.0, 0.0, 100.0, 60.0), 4)
    assert pmap.task_area == (0.0, 0.0, 84.0, 60.0) and pmap.depot_area == (88.0, 5.0, 98.0, 55.0)
    instance = load_instance(EXAMPLES / "instance.json")
    assert (instance.robots.shape, instance.tasks.shape, instance.map_name) == ((3, 2), (8, 2), "example")
    assert (problem.n_robots, problem.n_tasks, problem.map) == (3, 8, "example")
    assert list(problem.max_tasks) == [4, 4, 4] and list(problem.max_distance) == [300.0] * 3
    solution = load_solution(EXAMPLES / "solution.json", problem)
    assert len(solution.routes) == 3 and solution.info["compat"] == "default"
    cases = load_path_cases(EXAMPLES / "path-cases.json", pmap)
    assert cases.starts.shape == cases.goals.shape == (5, 2) and cases.robot_radius_m == 0.5
    with np.load(EXAMPLES / "matrices.npz") as archive:
        assert sorted(archive.files) == ["C_rt", "C_t", "C_tr", "build_time_s", "map", "planner", "robots", "seed",
                                         "tasks"]
        assert (str(archive["planner"]), str(archive["map"])) == ("exact", "example")
    known = load_best_known(EXAMPLES / "best-known.json")
    assert {entry.instance for entry in known.values()} == {"example:exact:T8R3-t0", "example:exact:T8R3-t1"}
    config = load_config(EXAMPLES / "grid.toml")
    assert [group.name for group in config.groups] == ["draws", "files"]
    assert config.groups[1].sources[0].paths == (str(EXAMPLES / "problem.json"),)
    rows, grids, best, _ = stored
    assert list(grids) == ["example"] and len(rows) == 9 and best.keys() == known.keys()


def test_the_examples_are_what_make_examples_writes(make_examples, tmp_path):
    make_examples.write_files(tmp_path)
    for name in ("map.json", "instance.json", "problem.json", "path-cases.json"):
        written, committed = (json.loads((folder / name).read_text()) for folder in (tmp_path, EXAMPLES))
        assert not same_json(written, committed), (name, same_json(written, committed)[:5])
    with np.load(tmp_path / "matrices.npz") as written, np.load(EXAMPLES / "matrices.npz") as committed:
        for key in ("robots", "tasks", "C_rt", "C_t", "C_tr"):
            assert np.allclose(written[key], committed[key], rtol=1e-12, atol=0), key
        assert int(written["seed"]) == int(committed["seed"])


def test_instance_problem_and_matrices_are_one_draw(problem):
    instance = load_instance(EXAMPLES / "instance.json")
    assert instance.seed == derive_seed("example", "T8R3", 0)  # the seed a grid draws T8R3 trial 0 with
    assert np.array_equal(problem.robots, instance.robots) and np.array_equal(problem.tasks, instance.tasks)
    with np.load(EXAMPLES / "matrices.npz") as archive:
        assert np.array_equal(archive["robots"], instance.robots)
        for key in ("C_rt", "C_t", "C_tr"):
            assert np.array_equal(archive[key], getattr(problem, key)), key


def test_the_solution_records_what_the_evaluator_computes(problem):
    document = json.loads((EXAMPLES / "solution.json").read_text())
    evaluation = evaluate(problem, load_solution(EXAMPLES / "solution.json", problem))
    assert document["distances"] == pytest.approx(list(evaluation.distances_m), rel=1e-12)
    assert document["max_distance"] == pytest.approx(evaluation.max_distance_m, rel=1e-12)
    assert document["total_distance"] == pytest.approx(evaluation.total_distance_m, rel=1e-12)
    assert document["feasible"] is evaluation.feasible is True and document["violations"] == []
    assert document["lower_bound_m"] == pytest.approx(lower_bound_m(problem), rel=1e-12)
    assert (document["solver"], document["problem"]) == ("auction", problem.name)


def test_the_path_cases_carry_the_exact_planners_optimum():
    pmap = load_map(EXAMPLES / "map.json")
    cases = load_path_cases(EXAMPLES / "path-cases.json", pmap)
    optimum = [case["optimum_m"] for case in json.loads((EXAMPLES / "path-cases.json").read_text())["cases"]]
    exact = path_planner("exact")(pmap, robot_radius_m=cases.robot_radius_m)
    assert list(exact.plan_lengths(cases.starts, cases.goals)) == pytest.approx(optimum, rel=1e-12)


def test_the_store_is_the_example_grids_store(problem, stored, monkeypatch):
    monkeypatch.chdir(REPO)  # the grid names its map relative to the current folder
    config = load_config(EXAMPLES / "grid.toml")
    rows, grids, best, done = stored
    assert done == {cell.key for cell in config.cells()}
    assert all(row["status"] == "ok" and row["concurrent_solves"] == 1 for row in rows)
    digest = problem_digest(problem)
    same_draw = {(row["instance"], row["trial"]) for row in rows if row["problem_hash"] == digest}
    assert same_draw == {("T8R3", 0), ("problem", 0)}  # problem.json is the grid's T8R3 trial-0 draw
    assert grids["example"]["planner"] == "exact" and grids["example"]["max_tasks"] == 4
    assert best[digest].max_distance_m == min(row["max_distance_m"] for row in rows
                                              if row["problem_hash"] == digest)


def test_the_docs_quote_the_examples_and_link_to_what_exists():
    docs = REPO / "docs"
    pages = {path.name: path.read_text() for path in docs.glob("*.md")}
    index = pages.pop("README.md")
    assert all(f"]({name})" in index for name in pages), sorted(n for n in pages if f"]({n})" not in index)
    everything = "\n".join(pages.values())
    for example in sorted(path.name for path in EXAMPLES.iterdir() if path.is_file()):
        assert f"examples/{example}" in everything, example
    assert (EXAMPLES / "map.json").read_text().strip() in pages["formats.md"]  # the map is quoted whole
    for name, text in pages.items():
        for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", text):
            assert (docs / target).exists(), (name, target)
