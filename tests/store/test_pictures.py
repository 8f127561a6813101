"""The route pictures' data in the results store: stored with the run it shows, read back exactly, planned
by `mrtpp store upgrade` for a store written before the table existed."""

import sqlite3
from dataclasses import replace

import numpy as np
import pytest

from mrtpp.core.errors import InputError
from mrtpp.experiments.grid import run_grid
from mrtpp.harness.config import BenchConfig, Group, RunKey, SolverEntry, config_to_dict, grid_rows
from mrtpp.harness.executors import LocalExecutor
from mrtpp.harness.routes import RoutePicture, picture_run, plan_route_picture
from mrtpp.store.results import ResultsStore
from mrtpp.store.upgrade import upgrade_folder


def small_config(**changes) -> BenchConfig:
    config = BenchConfig(name="test", groups=(Group.of("g", instances=["T6R2"]),),
                         solvers=(SolverEntry("lrca", "lrca"), SolverEntry("auction", "auction")), trials=2,
                         time_limit_s=30.0, grace_s=1.0, budget_s=1.0)
    return replace(config, **changes)


def same_picture(a: RoutePicture, b: RoutePicture) -> bool:
    """Equal to the last bit: every point, of every leg of every route."""
    legs = len(a.legs) == len(b.legs) and all(
        len(x) == len(y) and all(np.array_equal(p, q) for p, q in zip(x, y)) for x, y in zip(a.legs, b.legs))
    return np.array_equal(a.robots, b.robots) and np.array_equal(a.tasks, b.tasks) and legs


def test_a_picture_is_read_back_to_the_last_bit_under_its_run(tmp_path):
    rng = np.random.default_rng(3)
    picture = RoutePicture(rng.uniform(0, 1000, (2, 2)), rng.uniform(0, 1000, (3, 2)),
                           ((rng.uniform(0, 1000, (4, 2)), rng.uniform(0, 1000, (2, 2))), ()))
    key = RunKey("T3R2", 0, "auction", "h")
    with ResultsStore(tmp_path) as store:
        store.add_route_picture(key, picture)
    with ResultsStore(tmp_path) as store:
        assert store.route_picture_keys() == {key}
        assert same_picture(store.route_picture(key), picture)
        assert store.route_picture(key._replace(trial=1)) is None
        moved = RoutePicture(picture.robots + 1.0, picture.tasks, picture.legs)
        store.add_route_picture(key, moved)  # a second picture of the run replaces the first
        assert same_picture(store.route_picture(key), moved) and store.route_picture_keys() == {key}


def test_a_grid_run_stores_the_picture_of_the_run_its_report_shows(tmp_path):
    config = small_config()
    run_grid(config, tmp_path, LocalExecutor(1), workers=1)
    with ResultsStore(tmp_path) as store:
        rows = grid_rows(config, store.rows())
        run = picture_run(config, rows)
        assert (run.row["solver"], run.row["trial"]) == ("auction", 0)  # the preferred solver, the first trial
        assert store.route_picture_keys() == {run.key}
        stored = store.route_picture(run.key)
    assert same_picture(stored, plan_route_picture(config, run))
    assert [len(legs) for legs in stored.legs] == [len(route) + 1 for route in run.row["routes"]]
    assert stored.robots.shape == (2, 2) and stored.tasks.shape == (6, 2)


def _schema1_store(results_dir) -> None:
    """The store as mrtpp wrote it before the route pictures: no such table, user_version 1."""
    with sqlite3.connect(results_dir / "runs.sqlite") as db:
        db.execute("DROP TABLE route_pictures")
        db.execute("PRAGMA user_version = 1")


def test_the_upgrade_plans_the_pictures_of_a_store_written_before_them(tmp_path):
    config = small_config()
    run_grid(config, tmp_path, LocalExecutor(1), workers=1)
    with ResultsStore(tmp_path) as store:
        store.claim_grid("test", config_to_dict(config), config.identity())
        run = picture_run(config, grid_rows(config, store.rows()))
        planned = store.route_picture(run.key)
    _schema1_store(tmp_path)
    with pytest.raises(InputError, match="schema 1.*mrtpp store upgrade"):
        ResultsStore(tmp_path)
    lines = upgrade_folder(tmp_path)
    assert lines == [f"{tmp_path / 'runs.sqlite'}: converted schema 1 to 2, 1 grid(s), 0 runs re-keyed",
                     f"{tmp_path / 'runs.sqlite'}: 1 route picture(s) planned and stored"]
    with ResultsStore(tmp_path) as store:
        assert store.route_picture_keys() == {run.key}
        assert same_picture(store.route_picture(run.key), planned)
    with pytest.raises(InputError, match="nothing to convert"):
        upgrade_folder(tmp_path)


def test_the_upgrade_of_a_store_without_grids_plans_nothing(tmp_path):
    ResultsStore(tmp_path).close()
    _schema1_store(tmp_path)
    assert upgrade_folder(tmp_path) == [f"{tmp_path / 'runs.sqlite'}: converted schema 1 to 2, 0 grid(s), 0 runs "
                                        "re-keyed"]
    with ResultsStore(tmp_path) as store:
        assert store.route_picture_keys() == set()
