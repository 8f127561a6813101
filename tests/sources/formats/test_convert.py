"""`mrtpp convert` (other formats to mrtpp-problem/1) and `mrtpp bounds` (every bound of a problem)."""

from mrtpp.core.bounds import lower_bounds
from mrtpp.core.data import SCENARIO_DIR
from mrtpp.sources.formats import read_instance
from mrtpp.core.problem import load_problem
from repo_paths import REPO
from cli_runner import assert_bad_input, mrtpp

EUC5 = REPO / "tests" / "data" / "formats" / "euc5.tsp"


def test_convert_writes_a_problem_that_plan_solves(tmp_path):
    out = tmp_path / "euc5.json"
    result = mrtpp("convert", EUC5, "--robots", 2, "--depots", "1", "--max-tasks", 3, "--out", out)
    assert result.returncode == 0, result.stderr
    problem = load_problem(out)
    expected = read_instance(EUC5, robots=2, depots=1, max_tasks=3)
    assert (problem.n_robots, problem.n_tasks) == (2, 4) and (problem.max_tasks == 3).all()
    assert (problem.C_t == expected.C_t).all() and (problem.C_rt == expected.C_rt).all()
    assert mrtpp("plan", "--problem", out, "--solver", "auction").returncode == 0


def test_convert_without_robots_is_one_line_naming_the_file(tmp_path):
    assert_bad_input(mrtpp("convert", EUC5, "--out", tmp_path / "x.json"), "euc5.tsp")


def test_bounds_lists_every_bound_of_each_file():
    path = SCENARIO_DIR / "literature" / "mtsp51_3.txt"
    result = mrtpp("bounds", path)
    assert result.returncode == 0, result.stderr
    found = lower_bounds(read_instance(path))
    line = next(line for line in result.stdout.splitlines() if "mtsp51_3.txt" in line)
    for value in (found.round_trip_m, found.matching_m, found.forest_m, found.best_m):
        assert f"{value:.2f}" in line
