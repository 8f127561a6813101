"""Best-known solutions: keyed by problem content, kept in the store, exported, never undercut by a gap."""

import json
from dataclasses import replace

import numpy as np
import pytest

from mrtpp.bench.config import BenchConfig, Group, SolverEntry
from mrtpp.bench.executors import LocalExecutor
from mrtpp.bench.improve import improve, improvement_config
from mrtpp.bench.runner import run_grid
from mrtpp.bench.store import ResultsStore
from mrtpp.best_known import BestKnown, export, load_best_known, merge, problem_digest, save_best_known
from mrtpp.errors import InputError
from mrtpp.problem import Problem
from mrtpp.report.tables import summarise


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


def test_export_merges_the_store_into_the_file(tmp_path):
    save_best_known(tmp_path / "best-known.json", {"a": entry("a", 10.0), "b": entry("b", 5.0)})
    merged = export(tmp_path, {"a": entry("a", 8.0), "b": entry("b", 6.0)})
    assert {k: e.max_distance_m for k, e in merged.items()} == {"a": 8.0, "b": 5.0}
    assert load_best_known(tmp_path / "best-known.json") == merged


def small_config(**changes) -> BenchConfig:
    config = BenchConfig(name="t", groups=(Group("g", ("T8R2",)),), trials=2, time_limit_s=30.0, grace_s=1.0,
                         budget_s=1.0, solvers=(SolverEntry("auction", "auction"), SolverEntry("lrca", "lrca"),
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
