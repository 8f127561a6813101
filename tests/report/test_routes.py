"""The route picture of a grid's report (`<grid>-routes.png`): drawn from the store alone, the same picture
as planning its legs anew would draw, and one line instead of a picture when the store has no data for it."""

import sqlite3
from dataclasses import replace

import pytest

from mrtpp.core import registry
from mrtpp.experiments.grid import run_grid
from mrtpp.harness.config import BenchConfig, Group, SolverEntry, config_to_dict, grid_rows
from mrtpp.harness.executors import LocalExecutor
from mrtpp.harness.routes import picture_run
from mrtpp.maps import load_map
from mrtpp.report.build import build_report, rebuild_grid
from mrtpp.report.plots import plot_routes
from mrtpp.sources.draws import Draws
from mrtpp.sources.scenario import draw_instance
from mrtpp.store.results import ResultsStore
from repo_paths import REPO


def small_config(**changes) -> BenchConfig:
    config = BenchConfig(name="test", groups=(Group.of("g", instances=["T8R2"]),),
                         solvers=(SolverEntry("auction", "auction"),), trials=1, time_limit_s=30.0, grace_s=1.0,
                         budget_s=1.0)
    return replace(config, **changes)


@pytest.fixture
def no_planning(monkeypatch):
    """Drawing an instance or making a path planner fails the test."""
    def refuse(*args, **kwargs):
        raise AssertionError("the report planned or drew an instance")

    monkeypatch.setattr(Draws, "drawn", refuse)
    monkeypatch.setattr(registry, "path_planner", refuse)


def test_a_grid_run_gives_the_picture_that_planning_the_legs_anew_gives(tmp_path, monkeypatch):
    config = small_config()
    run_grid(config, tmp_path / "run", LocalExecutor(1), workers=1)
    with ResultsStore(tmp_path / "run") as store:
        rows = store.rows()
    with monkeypatch.context() as patch:
        patch.setattr(registry, "path_planner", lambda name: pytest.fail("the report made a path planner"))
        written = build_report("test", config, rows, tmp_path / "run")
    picture = tmp_path / "run" / "test-routes.png"
    assert picture in written
    # The picture as the report drew it when it planned each leg itself: the draw redone from its seed.
    chosen = picture_run(config, grid_rows(config, rows)).row
    pmap = load_map(config.map)
    instance = draw_instance(pmap, "T8R2", chosen["seed"], robot_radius_m=config.robot_radius_m)
    planner = registry.path_planner(config.planner)(pmap, robot_radius_m=config.robot_radius_m)
    legs = []
    for robot, route in enumerate(chosen["routes"]):
        stops = [instance.robots[robot], *instance.tasks[route], instance.robots[robot]]
        legs.append([planner.plan(a, b).points for a, b in zip(stops[:-1], stops[1:])])
    title = (f"T8R2 trial 0: auction, largest route {chosen['max_distance_m'] / 1000:.2f} km "
             f"({chosen['status']})")
    anew = plot_routes(pmap, instance.robots, instance.tasks, chosen["routes"], legs, tmp_path / "anew.png", title)
    assert picture.read_bytes() == anew.read_bytes()


@pytest.fixture
def stored_grid(tmp_path):
    """A small grid run into ``tmp_path``: its config and stored rows."""
    config = small_config()
    run_grid(config, tmp_path, LocalExecutor(1), workers=1)
    with ResultsStore(tmp_path) as store:
        return config, store.rows()


def test_the_report_draws_the_stored_picture_and_plans_nothing(tmp_path, stored_grid, no_planning):
    config, rows = stored_grid
    line = rebuild_grid("test", config_to_dict(config), rows, tmp_path, {})
    assert "\n" not in line and str(tmp_path / "test-routes.png") in line


def test_a_store_without_the_picture_data_says_so_in_one_line_and_draws_none(tmp_path, stored_grid, no_planning):
    config, rows = stored_grid
    with sqlite3.connect(tmp_path / "runs.sqlite") as db:
        db.execute("DELETE FROM route_pictures")
    (tmp_path / "test-routes.png").unlink(missing_ok=True)
    lines = rebuild_grid("test", config_to_dict(config), rows, tmp_path, {}).split("\n")
    assert len(lines) == 2 and "test-routes.png" not in lines[0]
    assert lines[1] == (f"test: test-routes.png not drawn: the store holds no paths of its run (T8R2 trial 0, "
                        f"auction); `mrtpp store upgrade --results {tmp_path}` plans them")
    assert not (tmp_path / "test-routes.png").exists()
    assert (tmp_path / "test.png").exists()  # the other pictures and tables are drawn as ever


def test_the_picture_shows_the_first_draw_of_another_family_than_the_papers():
    few = Group.of("few", instances=["T9R2", "T8R2"], family="few-robots")
    config = small_config(groups=(Group.of("paper", instances=["T8R2"]), few))
    rows = [{"instance": name, "trial": trial, "solver": solver, "routes": [[0], [1]]}
            for name in ("T8R2", "few-robots-T9R2") for trial in (1, 0) for solver in ("lrca", "auction")]
    run = picture_run(config, rows)
    assert (run.source, run.row["instance"], run.row["trial"], run.row["solver"]) == \
        (few.sources[0], "few-robots-T9R2", 0, "auction")
    assert picture_run(config, [r for r in rows if r["solver"] == "lrca"]).row["solver"] == "lrca"
    assert picture_run(config, [{**r, "routes": None} for r in rows]) is None
    files = Group.of("files", problems=[str(REPO / "examples" / "problem.json")])
    assert picture_run(small_config(groups=(files,)), [{**rows[0], "instance": "problem"}]) is None
