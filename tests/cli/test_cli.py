"""The command line end to end: outputs, and bad input as one line on stderr with exit code 2."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from cli_runner import assert_bad_input, mrtpp
from repo_paths import REPO


def test_maps_list_names_every_builtin_map():
    result = mrtpp("maps", "list")
    assert result.returncode == 0, result.stderr
    for name in ("large", "medium", "small"):
        assert name in result.stdout


@pytest.mark.parametrize("flag", ["--version", "-V"])
def test_version_prints_the_installed_version(flag):
    from importlib import metadata

    result = mrtpp(flag)
    assert result.returncode == 0, result.stderr
    assert result.stdout == f"mrtpp {metadata.version('mrtpp')}\n"


def test_maps_show_and_generate(tmp_path):
    png = tmp_path / "small.png"
    assert mrtpp("maps", "show", "small", "--out", png).returncode == 0
    assert png.stat().st_size > 1000
    out = tmp_path / "gen.json"
    result = mrtpp("maps", "generate", "small", "--seed", 5, "--out", out)
    assert result.returncode == 0, result.stderr
    assert json.loads(out.read_text())["format"] == "mrtpp-map/1"


def test_matrix_writes_matrices_and_reports_speed(tmp_path):
    out = tmp_path / "m.npz"
    result = mrtpp("matrix", "--map", "large", "--instance", "T10R2", "--seed", 1, "--planner", "exact",
                   "--out", out, "--no-cache")
    assert result.returncode == 0, result.stderr
    assert "pairs/s" in result.stdout
    with np.load(out) as data:
        assert data["C_t"].shape == (10, 10) and data["C_rt"].shape == (2, 10) and data["C_tr"].shape == (10, 2)


def test_paths_csv_has_the_documented_columns(tmp_path):
    cases = tmp_path / "cases.json"
    cases.write_text(json.dumps({"format": "mrtpp-path-cases/1", "map": "large", "robot_radius": 2.5,
                                 "cases": [{"start": [100.0, 100.0], "goal": [5900.0, 3900.0]},
                                           {"start": [3000.0, 200.0], "goal": [3100.0, 3800.0]}]}))
    out = tmp_path / "paths.csv"
    result = mrtpp("paths", "--map", "large", "--cases", cases, "--planners", "ovs,exact", "--out", out)
    assert result.returncode == 0, result.stderr
    rows = list(csv.DictReader(out.open()))
    assert list(rows[0]) == ["case", "planner", "length_m", "time_ms", "waypoints", "collision_free", "status",
                             "expansions"]
    assert [(r["case"], r["planner"]) for r in rows] == [("0", "ovs"), ("1", "ovs"), ("0", "exact"), ("1", "exact")]
    assert all(r["collision_free"] == "True" and r["status"] == "ok" for r in rows)
    by = {(r["case"], r["planner"]): float(r["length_m"]) for r in rows}
    assert by[("0", "exact")] <= by[("0", "ovs")] + 1e-6


def test_malformed_map_json(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert_bad_input(mrtpp("maps", "show", bad, "--out", tmp_path / "x.png"), "bad.json")


def test_map_with_a_two_vertex_polygon(tmp_path):
    bad = tmp_path / "thin.json"
    bad.write_text(json.dumps({"format": "mrtpp-map/1", "name": "thin", "bounds": [0, 0, 10, 10],
                               "obstacles": [[[1, 1], [2, 2]]], "task_area": [0, 0, 10, 10],
                               "depot_area": [9, 0, 10, 10]}))
    assert_bad_input(mrtpp("matrix", "--map", bad, "--instance", "T2R1", "--out", tmp_path / "m.npz"),
                     "thin.json", "obstacle 0")


@pytest.mark.parametrize("spec", ["T0R5", "banana"])
def test_bad_instance_spec(spec, tmp_path):
    assert_bad_input(mrtpp("matrix", "--map", "large", "--instance", spec, "--out", tmp_path / "m.npz"), spec)


def test_start_inside_an_obstacle(tmp_path):
    import shapely

    from mrtpp.maps import load_map

    point = shapely.Polygon(load_map("large").obstacles[0]).representative_point()
    inside = [point.x, point.y]
    cases = tmp_path / "cases.json"
    cases.write_text(json.dumps({"format": "mrtpp-path-cases/1", "map": "large", "robot_radius": 2.5,
                                 "cases": [{"start": [100.0, 100.0], "goal": [5900.0, 3900.0]},
                                           {"start": inside, "goal": [5900.0, 3900.0]}]}))
    assert_bad_input(mrtpp("paths", "--map", "large", "--cases", cases, "--out", tmp_path / "p.csv"),
                     "cases.json", "case 1 start", "obstacle")


def test_unknown_planner(tmp_path):
    assert_bad_input(mrtpp("matrix", "--map", "large", "--instance", "T2R1", "--planner", "teleport",
                           "--out", tmp_path / "m.npz"), "teleport")


def test_plan_writes_a_solution_document(test_data, tmp_path):
    out = tmp_path / "sol.json"
    result = mrtpp("plan", "--problem", test_data / "auction/T30R5-s2-exact.json", "--solver", "auction",
                   "--out", out)
    assert result.returncode == 0, result.stderr
    document = json.loads(out.read_text())
    assert document["format"] == "mrtpp-solution/1" and document["feasible"] is True
    for key in ("routes", "distances", "max_distance", "total_distance", "violations", "solve_time_s"):
        assert key in document
    assert "largest route" in result.stdout and "lower bound" in result.stdout


def test_plan_reference_reproduces_the_released_routes(test_data, tmp_path):
    problem = test_data / "auction/T200R20-s1-exact.json"
    out = tmp_path / "sol.json"
    result = mrtpp("plan", "--problem", problem, "--solver", "lrca", "--compat", "reference", "--out", out)
    expected = json.loads(problem.read_text())["expected"]["reference"]["lrca"]["routes"]
    assert json.loads(out.read_text())["routes"] == expected
    assert result.returncode == 1 and "more than" in result.stdout  # the released routes exceed max_tasks


def test_reproduce_paths_runs_the_fig3_experiment_end_to_end(tmp_path):
    # one pair per map; the medium and large envs on the smaller built-in maps, to stay within seconds
    result = mrtpp("reproduce", "paths", "--queries", 1, "--map", "medium=small", "--map", "large=medium",
                   "--results", tmp_path)
    assert result.returncode == 0, result.stderr
    summary = list(csv.DictReader((tmp_path / "paths.csv").open()))
    assert [(r["env"], r["tests"]) for r in summary] == [(env, "1") for env in ("small", "medium", "large")
                                                         for _ in range(6)]
    assert {r["planner"] for r in summary} == {"ovs", "exact", "astar", "jps", "rrtstar", "neural-astar"}
    assert all(r["collisions"] == "0" for r in summary)
    assert "# Path planners (Fig. 3, Section V-A)" in result.stdout
    assert result.stdout.strip().endswith(f"wrote {tmp_path / 'paths.csv'}, {tmp_path / 'paths.md'}, "
                                          f"{tmp_path / 'paths.png'}")
    assert (tmp_path / "paths.png").stat().st_size > 0
    assert json.loads((tmp_path / "paths" / "large-cases.json").read_text())["map"] == "medium"


def test_maps_figure_draws_the_builtin_maps_and_needs_the_paper_maps_only_when_asked(tmp_path):
    result = mrtpp("maps", "figure", "--out", tmp_path / "maps.png", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "maps.png").stat().st_size > 0
    assert_bad_input(mrtpp("maps", "figure", "--out", tmp_path / "paper.png", "--paper-maps", tmp_path),
                     "paper-large-map.json")
    assert not (tmp_path / "paper.png").exists()


def test_plan_unknown_solver(test_data):
    assert_bad_input(mrtpp("plan", "--problem", test_data / "auction/T30R5-s2-exact.json",
                           "--solver", "magic"), "magic")


def test_plan_problem_with_a_negative_cost(test_data, tmp_path):
    data = json.loads((test_data / "auction/T30R5-s2-exact.json").read_text())
    data["costs"]["task_task"][3][4] = -1.0
    bad = tmp_path / "neg.json"
    bad.write_text(json.dumps(data))
    assert_bad_input(mrtpp("plan", "--problem", bad, "--solver", "auction"), "neg.json", "task_task")


def test_plan_compat_for_a_solver_without_it(test_data, monkeypatch):
    assert_bad_input(mrtpp("plan", "--problem", test_data / "auction/T30R5-s2-exact.json",
                           "--solver", "auction", "--compat", "sideways"), "sideways")


@pytest.fixture(scope="module")
def stored_results(tmp_path_factory):
    """A results folder holding one small finished bench grid."""
    folder = tmp_path_factory.mktemp("stored")
    result = mrtpp("bench", "T6R2", "--trials", "1", "--solvers", "auction", "--results", folder)
    assert result.returncode == 0, result.stderr
    return folder


def _snapshot(folder) -> dict:
    return {path.name: path.read_bytes() for path in sorted(folder.iterdir()) if path.is_file()}


BAD_BENCH_INPUT = [
    (["bench", "banana"], "banana"),
    (["bench", "T10R2", "--solvers", "magic"], "magic"),
    (["bench", "T10R2", "--trials", "0"], "trials"),
    (["bench", "T10R2", "--budget", "700", "--time-limit", "600"], "budget_s"),
    (["bench", "T10R2", "--budget", "5", "--time-limit", "5"], "budget_s"),
    (["bench", "T10R2", "--time-limit", "-1"], "time_limit_s"),
    (["bench", "T200R50", "--map", "/nonexistent.json"], "/nonexistent.json"),
    (["bench", "T10R2", "--map", "medium"], "depot_area"),
    (["bench", "T10R2", "--planner", "teleport"], "teleport"),
    (["bench", "T100R2"], "max_tasks"),
    (["bench", "T10R2", "--workers", "0"], "--workers"),
    (["bench", "T10R2", "--matrix-workers", "0"], "--matrix-workers"),
    (["bench", "T10R2", "--max-tasks", "0"], "max_tasks"),
    (["bench", "T10R2", "--max-distance", "-5"], "max_distance_m"),
    (["bench", "T10R2", "--robot-radius", "0"], "robot_radius_m"),
    (["reproduce", "no-such-grid"], "no-such-grid"),
    (["reproduce", "smoke", "--queries", "5"], "--queries does not apply to study 'smoke' (a grid)"),
    (["reproduce", "smoke", "--solvers", "magic"], "no solver 'magic' in study 'smoke'"),
    (["reproduce", "paths", "--trials", "2"], "--trials does not apply to study 'paths' (a paths study)"),
]


@pytest.mark.parametrize("args, needle", BAD_BENCH_INPUT)
def test_bench_bad_input_leaves_the_store_as_it_was(args, needle, stored_results, tmp_path):
    before = _snapshot(stored_results)
    assert_bad_input(mrtpp(*args, "--results", stored_results), needle)
    assert _snapshot(stored_results) == before


def test_bad_input_creates_no_results_folder(tmp_path):
    assert_bad_input(mrtpp("bench", "T200R50", "--map", "/nonexistent.json", "--results", tmp_path / "fresh"),
                     "/nonexistent.json")
    assert not (tmp_path / "fresh").exists()


def test_report_without_a_store():
    assert_bad_input(mrtpp("report", "--results", "/nonexistent/results"), "runs.sqlite")


def test_a_damaged_store_is_one_line(tmp_path):
    (tmp_path / "runs.sqlite").write_bytes(b"not a database" * 200)
    for args in (["bench", "T6R2", "--solvers", "auction"], ["report"]):
        assert_bad_input(mrtpp(*args, "--results", tmp_path), "runs.sqlite", "not a readable mrtpp results store")
    assert (tmp_path / "runs.sqlite").read_bytes() == b"not a database" * 200


def test_other_settings_make_a_grid_of_their_own(stored_results):
    first_table = (stored_results / "bench-T6R2.csv").read_bytes()
    result = mrtpp("bench", "T6R2", "--trials", "1", "--solvers", "auction", "--time-limit", "5",
                   "--results", stored_results)
    assert result.returncode == 0, result.stderr
    assert "fitted under the 5 s limit: 4 s" in result.stderr
    assert (stored_results / "bench-T6R2-limit5s.csv").exists()
    assert (stored_results / "bench-T6R2.csv").read_bytes() == first_table
    listed = mrtpp("report", "--results", stored_results)
    assert listed.returncode == 0 and "bench-T6R2:" in listed.stdout and "bench-T6R2-limit5s:" in listed.stdout


def test_mrtpp_solvers_plugs_in_a_solver(tmp_path):
    import os

    env = {**os.environ, "MRTPP_SOLVERS": "sleepy=tests.solvers_for_tests:SleepySolver"}
    result = subprocess.run([sys.executable, "-m", "mrtpp", "bench", "T6R2", "--trials", "1", "--solvers",
                             "sleepy,auction", "--results", str(tmp_path)], capture_output=True, text=True,
                            cwd=REPO, env=env, timeout=300)
    assert result.returncode == 0, result.stderr
    rows = list(csv.DictReader((tmp_path / "bench-T6R2.csv").open()))
    assert {r["solver"] for r in rows} == {"sleepy", "auction"}


def _gone(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


def test_sigterm_stops_a_background_run_cleanly(tmp_path):
    """``kill PID`` (how a run under nohup is stopped) kills the solve, keeps finished runs, closes the store."""
    import os
    import signal
    import sqlite3
    import time

    pid_file = tmp_path / "solver.pid"
    env = {**os.environ, "MRTPP_SOLVERS": "napping=tests.solvers_for_tests:NappingSolver",
           "MRTPP_TEST_PID_FILE": str(pid_file)}
    results = tmp_path / "results"
    run = subprocess.Popen([sys.executable, "-m", "mrtpp", "bench", "T6R2", "--trials", "1", "--solvers",
                            "auction,napping", "--time-limit", "300", "--results", str(results)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO, env=env)
    try:
        for _ in range(1200):
            if pid_file.exists() and pid_file.read_text():
                break
            assert run.poll() is None, run.communicate()
            time.sleep(0.1)
        solver_pid = int(pid_file.read_text())
        run.send_signal(signal.SIGTERM)
        _, stderr = run.communicate(timeout=60)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 130, stderr
    assert "interrupted: every finished run is stored" in stderr
    deadline = time.monotonic() + 10
    while not _gone(solver_pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _gone(solver_pid)
    assert not (results / "runs.sqlite-wal").exists()
    with sqlite3.connect(results / "runs.sqlite") as db:
        stored = db.execute("select solver, status from runs").fetchall()
    assert stored == [("auction", "ok")]


def test_matrix_json_is_the_problem_that_plan_and_a_grid_read(tmp_path):
    from mrtpp.harness.plan import plan_problem
    from mrtpp.sources.formats import read_problem, write_problem
    from mrtpp.core.problem import Problem, Solution, evaluate, load_problem

    common = ("matrix", "--instance", "T10R2", "--seed", 1, "--planner", "exact", "--no-cache")
    assert mrtpp(*common, "--out", tmp_path / "m.npz").returncode == 0
    result = mrtpp(*common, "--out", tmp_path / "p.json")
    assert result.returncode == 0, result.stderr
    problem = load_problem(tmp_path / "p.json")
    with np.load(tmp_path / "m.npz") as data:
        for key in ("robots", "tasks", "C_rt", "C_t", "C_tr"):
            assert np.array_equal(getattr(problem, key), data[key]), key
        from_npz = Problem.from_matrices("npz", data["robots"], data["tasks"], data["C_rt"], data["C_t"], data["C_tr"])
    assert (problem.name, problem.map) == ("T10R2-s1", "large")
    assert (problem.max_tasks == 15).all() and (problem.max_distance == 15000.0).all()  # Table I's limits
    assert np.array_equal(read_problem(str(tmp_path / "p.json"), {}).C_t, problem.C_t)  # a grid's problems = [...]
    solved = mrtpp("plan", "--problem", tmp_path / "p.json", "--solver", "auction", "--solver-seed", 0,
                   "--out", tmp_path / "sol.json")
    assert solved.returncode == 0, solved.stderr
    document = json.loads((tmp_path / "sol.json").read_text())
    on_npz = plan_problem(write_problem(from_npz, tmp_path / "npz.json"), "auction", compat=None, time_limit_s=600.0,
                          budget_s=None, seed=0)
    assert on_npz.document["routes"] == document["routes"]
    assert evaluate(from_npz, Solution(document["routes"])).max_distance_m == pytest.approx(document["max_distance"])


def test_matrix_limits_and_robot_radius_reach_the_problem(tmp_path):
    from mrtpp.sources.costs import build_cost_matrices
    from mrtpp.maps import load_map
    from mrtpp.core.problem import load_problem
    from mrtpp.sources.scenario import draw_instance

    out = tmp_path / "p.json"
    result = mrtpp("matrix", "--instance", "T10R2", "--seed", 1, "--planner", "exact", "--no-cache", "--max-tasks", 6,
                   "--max-distance", 12000, "--robot-radius", 3, "--out", out)
    assert result.returncode == 0, result.stderr
    problem = load_problem(out)
    assert (problem.max_tasks == 6).all() and (problem.max_distance == 12000.0).all()
    pmap = load_map("large")
    wide = build_cost_matrices(pmap, draw_instance(pmap, "T10R2", 1, robot_radius_m=3.0), "exact", robot_radius_m=3.0)
    usual = build_cost_matrices(pmap, draw_instance(pmap, "T10R2", 1), "exact")
    assert np.array_equal(problem.C_t, wide.C_t) and not np.array_equal(problem.C_t, usual.C_t)
    assert_bad_input(mrtpp("matrix", "--instance", "T10R2", "--max-tasks", 2, "--out", tmp_path / "q.json"),
                     "2 robots x --max-tasks 2 cannot take 10 tasks")
    assert_bad_input(mrtpp("matrix", "--instance", "T10R2", "--out", tmp_path / "q.csv"), "q.csv", ".json", ".npz")
    assert not (tmp_path / "q.json").exists()


def test_outputs_land_under_results_by_default(tmp_path):
    cases = tmp_path / "cases.json"
    cases.write_text(json.dumps({"format": "mrtpp-path-cases/1", "map": "large", "robot_radius": 2.5,
                                 "cases": [{"start": [100.0, 100.0], "goal": [5900.0, 3900.0]}]}))
    runs = [("matrix", "--instance", "T10R2", "--seed", 1, "--planner", "exact", "--no-cache"),
            ("paths", "--map", "large", "--cases", cases, "--planners", "exact"),
            ("maps", "show", "small")]
    for args in runs:
        result = mrtpp(*args, cwd=tmp_path)
        assert result.returncode == 0, result.stderr
    results = tmp_path / "results"
    assert sorted(str(path.relative_to(results)) for path in results.rglob("*") if path.is_file()) == [
        "cases/cases.csv", "maps/small.png", "problems/large-T10R2-s1-exact.json"]


def test_bench_limits_and_robot_radius_make_a_grid_of_their_own(tmp_path):
    import sqlite3
    from dataclasses import replace

    from mrtpp.harness.config import bench_grid, grid_name
    from mrtpp.experiments.grid import pending_jobs
    from mrtpp.maps import load_map
    from mrtpp.sources.scenario import derive_seed, draw_instance

    config, defaults, _ = bench_grid("T6R2", max_tasks=4, max_distance_m=20000.0, robot_radius_m=3.0)
    assert grid_name(config, defaults) == "bench-T6R2-r3m-cap4-dmax20km"
    (job,) = pending_jobs(replace(config, trials=1, solvers=config.solvers[:1]), set(), cache_dir=None, workers=1)
    assert (job.problem.max_tasks == 4).all() and (job.problem.max_distance == 20000.0).all()
    pmap = load_map("large")
    drawn = draw_instance(pmap, "T6R2", derive_seed(pmap.name, "T6R2", 0), robot_radius_m=3.0)
    assert np.array_equal(job.problem.tasks, drawn.tasks)
    result = mrtpp("bench", "T6R2", "--trials", 1, "--solvers", "auction", "--max-tasks", 4, "--max-distance", 20000,
                   "--robot-radius", 3, "--matrix-workers", 1, "--results", tmp_path, "--best-known",
                   tmp_path / "bk.json")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "bench-T6R2-r3m-cap4-dmax20km.csv").exists()
    with sqlite3.connect(tmp_path / "runs.sqlite") as db:
        (stored,) = db.execute("SELECT config FROM grids").fetchone()
    stored = json.loads(stored)
    assert (stored["max_tasks"], stored["max_distance_m"], stored["robot_radius_m"]) == (4, 20000.0, 3.0)


def test_reproduce_solvers_runs_only_the_named_solvers_of_a_grid(tmp_path):
    import sqlite3

    path = tmp_path / "pick.toml"
    path.write_text('kind = "grid"\nname = "pick"\ntrials = 1\ntime_limit_s = 60\nbudget_s = 1\n'
                    '[[groups]]\ninstances = ["T6R2"]\n'
                    '[[solvers]]\nname = "auction"\nlabel = "lmta"\n[[solvers]]\nname = "lrca"\n')
    args = ("reproduce", path, "--results", tmp_path / "r", "--best-known", tmp_path / "bk.json")
    assert_bad_input(mrtpp(*args, "--solvers", "lmta,cbba"), "no solver 'cbba' in study 'pick'",
                     "(its solvers: lmta, auction, lrca)")
    result = mrtpp(*args, "--solvers", "lmta")
    assert result.returncode == 0, result.stderr
    assert "runs: 1 new, 0 already stored" in result.stdout
    with sqlite3.connect(tmp_path / "r" / "runs.sqlite") as db:
        assert db.execute("SELECT solver FROM runs").fetchall() == [("lmta",)]


def test_a_bench_of_one_solver_reports_the_whole_stored_grid(tmp_path):
    first = mrtpp("bench", "T6R2", "--trials", "1", "--solvers", "auction,lrca", "--results", tmp_path)
    assert first.returncode == 0, first.stderr
    again = mrtpp("bench", "T6R2", "--trials", "1", "--solvers", "lrca", "--results", tmp_path)
    assert again.returncode == 0, again.stderr
    table = (tmp_path / "bench-T6R2.md").read_text()
    assert "| auction |" in table and "| lrca |" in table
