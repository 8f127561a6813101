"""Best-known solutions: keyed by problem content, kept in the store, one registry for every results folder,
never undercut by a gap."""

import json
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from mrtpp.harness.config import BenchConfig, Group, SolverEntry
from mrtpp.harness.executors import LocalExecutor
from mrtpp.experiments.improve import draw_lines, improve, improvement_config, improvement_grid
from mrtpp.experiments.grid import run_grid
from mrtpp.store.results import ResultsStore
from mrtpp.store.best_known import (DEFAULT_REGISTRY, REGISTRY_ENV, BestKnown, attribution_line, found_by, load_best_known,
                               merge, offer_to_registry, problem_digest, registry_path, save_best_known)
from mrtpp.core.errors import InputError
from mrtpp.core.problem import Problem
from mrtpp.report.tables import summarise
from repo_paths import REPO


def tiny_problem(shift: float = 0.0, max_tasks: int = 3) -> Problem:
    rng = np.random.default_rng(1)
    return Problem.from_matrices("tiny", rng.random((2, 2)), rng.random((4, 2)), rng.random((2, 4)) + shift,
                                 rng.random((4, 4)), rng.random((4, 2)), max_tasks=max_tasks)


def entry(key: str, length_m: float, found: str = "2026-01-01") -> BestKnown:
    return BestKnown(key, f"inst-{key}", length_m, [[0], [1]], "auction", found)


def test_the_digest_follows_matrices_and_limits_only():
    base = tiny_problem()
    assert problem_digest(base) == problem_digest(tiny_problem())
    assert problem_digest(base) != problem_digest(tiny_problem(shift=1e-9))
    assert problem_digest(base) != problem_digest(tiny_problem(max_tasks=4))
    renamed = Problem.from_matrices("other", base.robots + 5, base.tasks, base.C_rt, base.C_t, base.C_tr, max_tasks=3)
    assert problem_digest(renamed) == problem_digest(base)  # positions and names do not change answers


def test_merge_keeps_the_shorter_and_on_a_tie_the_earlier():
    merged = merge({"a": entry("a", 10.0, "t1"), "b": entry("b", 5.0)}, {"a": entry("a", 10.0, "t2"),
                                                                        "c": entry("c", 1.0)})
    assert merged["a"].found_at == "t1" and set(merged) == {"a", "b", "c"}
    assert merge({"a": entry("a", 10.0)}, {"a": entry("a", 9.0)})["a"].max_distance_m == 9.0


def test_the_file_round_trips_and_bad_files_are_one_line(tmp_path):
    table = {"a": entry("a", 10.5), "b": entry("b", 3.25)}
    path = save_best_known(tmp_path / "best-known.json", table)
    assert load_best_known(path) == table
    assert load_best_known(tmp_path / "absent.json") == {}
    for text in ("{", json.dumps({"format": "x"}), json.dumps({"format": "mrtpp-best-known/1",
                                                                "instances": {"a": {"instance": "i"}}})):
        path.write_text(text)
        with pytest.raises(InputError) as caught:
            load_best_known(path)
        assert "\n" not in str(caught.value) and "best-known.json" in str(caught.value)


def test_offering_merges_a_store_into_the_registry(tmp_path):
    registry = tmp_path / "shared" / "best-known.json"
    save_best_known(registry, {"a": entry("a", 10.0), "b": entry("b", 5.0)})
    merged = offer_to_registry({"a": entry("a", 8.0), "b": entry("b", 6.0)}, registry)
    assert {k: e.max_distance_m for k, e in merged.items()} == {"a": 8.0, "b": 5.0}
    assert load_best_known(registry) == merged
    before = registry.stat().st_mtime_ns
    assert offer_to_registry({"b": entry("b", 7.0)}, registry) == merged
    assert registry.stat().st_mtime_ns == before  # nothing better: the file is not rewritten
    assert sorted(p.name for p in registry.parent.iterdir()) == ["best-known.json"]  # no temporary left
    with pytest.raises(InputError, match="is a folder"):
        offer_to_registry({}, tmp_path)


def test_the_option_beats_the_environment_which_beats_the_default(monkeypatch, tmp_path):
    monkeypatch.delenv(REGISTRY_ENV, raising=False)
    assert registry_path() == DEFAULT_REGISTRY == registry_path("")
    assert str(DEFAULT_REGISTRY) == "results/best-known.json"
    monkeypatch.setenv(REGISTRY_ENV, str(tmp_path / "env.json"))
    assert registry_path() == tmp_path / "env.json"
    assert registry_path(tmp_path / "option.json") == tmp_path / "option.json"
    monkeypatch.setenv(REGISTRY_ENV, "")
    assert registry_path() == DEFAULT_REGISTRY


def test_the_attribution_counts_solver_labels_without_settings():
    table = {"a": replace(entry("a", 1.0), solver='auction-ls {"budget_s": 10.0}'),
             "b": replace(entry("b", 1.0), solver='auction-ls {"budget_s": 5.0} seed 0'),
             "c": replace(entry("c", 1.0), solver='lkh3-minmax {"budget_s": 10.0}')}
    assert found_by(table, ["a", "b", "c", "d"]) == {"auction-ls": 2, "lkh3-minmax": 1}
    assert attribution_line(table, ["a", "b", "c", "d"], reached=2) == (
        "Best-known solutions of this grid's 4 draws: found by auction-ls 2, lkh3-minmax 1; none known for 1; "
        "2 reached by a run of this grid.")
    assert attribution_line({}, ["x"]) == "Best-known solutions of this grid's 1 draw: none known."


def small_config(**changes) -> BenchConfig:
    config = BenchConfig(name="t", groups=(Group.of("g", instances=["T8R2"]),), trials=2, time_limit_s=30.0,
                         grace_s=1.0, budget_s=1.0,
                         solvers=(SolverEntry("auction", "auction"), SolverEntry("lrca", "lrca"),
                                  SolverEntry("cbba", "cbba")))
    return replace(config, **changes)


def test_every_feasible_run_is_offered_and_no_gap_to_the_best_known_is_negative(tmp_path):
    config = small_config()
    run_grid(config, tmp_path, LocalExecutor(2), workers=2)
    with ResultsStore(tmp_path) as store:
        rows, best = store.rows(), store.best_known()
    assert len(best) == 2  # one per draw
    for key, known in best.items():
        mine = [r for r in rows if r["problem_hash"] == key and r["status"] == "ok"]
        assert known.max_distance_m == min(r["max_distance_m"] for r in mine)
    table = summarise(rows, best_known_m={k: e.max_distance_m for k, e in best.items()})
    assert (table["gap_best_known_pct_mean"] >= 0.0).all()
    assert np.allclose(table["best_known_km"], np.mean([e.max_distance_m for e in best.values()]) / 1000.0)


def test_improve_lowers_the_best_known_with_budgeted_searches(tmp_path):
    base = small_config(solvers=(SolverEntry("auction", "auction"),), trials=1)
    run_grid(base, tmp_path, LocalExecutor(1), workers=1)
    with ResultsStore(tmp_path) as store:
        (before,) = store.best_known().values()
        config = improvement_config(base, ("ortools-minmax",), budget_s=0.5)
        improve(config, store, LocalExecutor(1), seeds=2, workers=1, cache_dir=tmp_path / "cache")
        (after,) = store.best_known().values()
    assert after.problem_hash == before.problem_hash
    assert after.max_distance_m <= before.max_distance_m
    with pytest.raises(InputError, match="not an anytime search"):
        improvement_config(base, ("auction",), budget_s=1.0)


def test_improve_takes_the_bench_draws_of_its_spec_and_lists_only_them():
    config = improvement_grid("T8R2", trials=1, budget_s=2.0, seeds=1, solvers=("auction-ls",), planner="exact")
    assert config.name == "best-known-T8R2" and config.planner == "exact" and config.trials == 1
    assert [e.name for e in config.solvers] == ["auction-ls"] and (config.budget_s, config.time_limit_s) == (2.0, 12.0)
    merged = {key: BestKnown(key, f"large:exact:{name}", 1000.0, [], "auction-ls", "")
              for key, name in (("a", "T8R2-t0"), ("b", "T8R2-t1"), ("c", "T80R2-t0"))}
    assert draw_lines(config, merged, {"a": entry("a", 1100.0)}) == [
        "large:exact:T8R2-t0: 1000.0 m by auction-ls (was 1100.0 m)"]
    assert draw_lines(config, merged, {}) == ["large:exact:T8R2-t0: 1000.0 m by auction-ls (was none)"]
    with pytest.raises(InputError, match="--trials and --solver-seeds must be at least 1"):
        improvement_grid("T8R2", trials=1, budget_s=0.0, seeds=1)
    with pytest.raises(InputError, match="not an anytime search"):
        improvement_grid("T8R2", trials=1, budget_s=1.0, seeds=1, solvers=("auction",))


def _mrtpp(*args, registry=None, cwd=REPO):
    env = {k: v for k, v in os.environ.items() if k != REGISTRY_ENV}
    if registry is not None:
        env[REGISTRY_ENV] = str(registry)
    result = subprocess.run([sys.executable, "-m", "mrtpp", *map(str, args)], capture_output=True, text=True,
                            cwd=cwd, env=env, timeout=600)
    assert result.returncode == 0, result.stderr
    return result


def _grid_best_km(folder, grid) -> set:
    import pandas as pd

    return set(pd.read_csv(folder / f"{grid}.csv")["best_known_km"])


@pytest.fixture(scope="module")
def two_folders(tmp_path_factory):
    """The draw T30R5 trial 0 in two results folders, by two grids, offered to one registry."""
    root = tmp_path_factory.mktemp("two-folders")
    registry = root / "registry" / "best-known.json"
    _mrtpp("bench", "T30R5", "--trials", "1", "--solvers", "auction", "--results", root / "a", registry=registry)
    _mrtpp("bench", "T30R5", "--trials", "1", "--solvers", "auction-ls,lrca", "--time-limit", "5",
           "--results", root / "b", registry=registry)
    return root, registry


def test_the_same_problem_from_two_results_folders_ends_in_the_one_registry(two_folders):
    root, registry = two_folders
    stores = []
    for folder in ("a", "b"):
        assert not (root / folder / "best-known.json").exists()
        with ResultsStore(root / folder) as store:
            stores.append(store.best_known())
    assert set(stores[0]) == set(stores[1])  # the same draw, by content
    (key,) = stores[0]
    (kept,) = load_best_known(registry).values()
    assert kept.problem_hash == key
    assert kept.max_distance_m == min(stores[0][key].max_distance_m, stores[1][key].max_distance_m)


def test_gaps_of_two_grids_over_the_same_draw_use_the_same_best_known(two_folders):
    root, registry = two_folders
    _mrtpp("report", "--results", root / "a", registry=registry)  # grid a ran before b offered its answers
    (kept,) = load_best_known(registry).values()
    (km,) = _grid_best_km(root / "a", "bench-T30R5")
    assert _grid_best_km(root / "b", "bench-T30R5-limit5s") == {km}
    assert km == pytest.approx(kept.max_distance_m / 1000, abs=1e-4)  # the csv keeps 6 digits
    line = f"found by {kept.solver.split()[0]} 1"
    assert line in (root / "a" / "bench-T30R5.md").read_text()
    assert line in (root / "b" / "bench-T30R5-limit5s.md").read_text()
    shown = _mrtpp("best-known", "show", "--results", root / "a", registry=registry).stdout
    assert f"bench-T30R5: Best-known solutions of this grid's 1 draw: {line}" in shown


def test_the_option_and_the_environment_variable_pick_the_registry(two_folders, tmp_path):
    root, registry = two_folders
    chosen, ignored = tmp_path / "option.json", tmp_path / "env.json"
    listed = _mrtpp("report", "--results", root / "a", "--best-known", chosen, registry=ignored).stdout
    with ResultsStore(root / "a") as store:
        stored = store.best_known()  # what a fresh registry receives from folder a
    assert load_best_known(chosen) == stored and not ignored.exists()
    assert str(chosen) in listed
    _mrtpp("report", "--results", root / "a", registry=ignored)
    assert load_best_known(ignored) == stored
    _mrtpp("report", "--results", root / "a", cwd=tmp_path)  # neither: results/best-known.json here
    assert load_best_known(tmp_path / "results" / "best-known.json") == stored
