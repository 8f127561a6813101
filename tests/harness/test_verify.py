"""``mrtpp report --verify``: stored deterministic runs rerun to the same routes; a changed row is caught."""

import json
import sqlite3

from mrtpp.harness.config import BenchConfig, Group, SolverEntry
from mrtpp.harness.executors import LocalExecutor
from mrtpp.experiments.grid import run_grid
from mrtpp.store.results import ResultsStore
from mrtpp.experiments.verify import deterministic_rows, verify


def test_stored_runs_rerun_to_the_same_routes_and_a_changed_one_is_caught(tmp_path):
    config = BenchConfig(name="v", groups=(Group.of("g", instances=["T8R2"]),), trials=2, time_limit_s=30.0,
                         grace_s=1.0, budget_s=0.2,
                         solvers=tuple(SolverEntry(n, n) for n in ("auction", "lrca", "ortools-minmax")))
    run_grid(config, tmp_path, LocalExecutor(2), workers=2)
    with ResultsStore(tmp_path) as store:
        rows = store.rows()
    chosen = deterministic_rows(config, rows)
    assert [r["solver"] for r in chosen] == ["auction", "lrca"] * 2  # round-robin, the anytime search left out
    checks = verify(config, rows, sample=100, cache_dir=tmp_path / "cache", workers=1)
    assert len(checks) == 4 and all(c.same for c in checks)
    with sqlite3.connect(tmp_path / "runs.sqlite") as db:
        (routes,) = db.execute("SELECT routes FROM runs WHERE solver = 'lrca' AND trial = 0 AND instance = 'T8R2'")
        changed = json.loads(routes[0])
        changed[0], changed[1] = changed[1], changed[0]
        db.execute("UPDATE runs SET routes = ? WHERE solver = 'lrca' AND trial = 0 AND instance = 'T8R2'",
                   (json.dumps(changed),))
    with ResultsStore(tmp_path) as store:
        rows = store.rows()
    checks = verify(config, rows, sample=2, cache_dir=tmp_path / "cache", workers=1)
    assert [(c.instance, c.trial, c.solver, c.same) for c in checks] == [("T8R2", 0, "auction", True),
                                                                         ("T8R2", 0, "lrca", False)]
