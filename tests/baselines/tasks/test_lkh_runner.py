"""LKH-3 in a child process: problems that break it end in a clean LKHError, and the parent lives on."""

import numpy as np
import pytest

from mrtpp.baselines.tasks import lkh_runner
from mrtpp.baselines.tasks.lkh_runner import LKHError, LKHJob, LKHTimeout

SQUARE = np.array([[0, 3, 4, 5], [3, 0, 5, 4], [4, 5, 0, 3], [5, 4, 3, 0]])

CVRP_WITH_DEMANDS = """NAME : crash
TYPE : CVRP
DIMENSION : 4
CAPACITY : 2
EDGE_WEIGHT_TYPE : EXPLICIT
EDGE_WEIGHT_FORMAT : FULL_MATRIX
EDGE_WEIGHT_SECTION
0 1 2 3
1 0 1 2
2 1 0 1
3 2 1 0
DEMAND_SECTION
1 0
2 1
3 1
4 1
DEPOT_SECTION
1
-1
EOF
"""

needs_elkai = pytest.mark.skipif(lkh_runner.lkh_executable() is not None,
                                 reason="an LKH executable on PATH replaces elkai")


def test_solves_a_small_atsp_and_returns_every_node_once():
    text = lkh_runner.tsplib_problem("square", "ATSP", SQUARE)
    [tour] = lkh_runner.solve([LKHJob("square", text, {"RUNS": 1, "SEED": 1, "TRACE_LEVEL": 0})], timeout_s=30.0)
    assert sorted(tour) == [1, 2, 3, 4]


def test_a_broken_problem_file_is_a_clean_error():
    broken = lkh_runner.tsplib_problem("broken", "ATSP", SQUARE).replace("0 3 4 5", "0 3 x")
    with pytest.raises(LKHError, match="broken"):
        lkh_runner.solve([LKHJob("broken", broken, {"RUNS": 1})], timeout_s=30.0)
    # the parent still runs LKH afterwards
    good = lkh_runner.tsplib_problem("square", "ATSP", SQUARE)
    assert len(lkh_runner.solve([LKHJob("square", good, {"RUNS": 1})], timeout_s=30.0)[0]) == 4


def test_the_error_names_the_failing_job_of_a_batch():
    good = LKHJob("fine", lkh_runner.tsplib_problem("fine", "ATSP", SQUARE), {"RUNS": 1})
    bad = LKHJob("truncated", "NAME : truncated\nTYPE : ATSP\n", {"RUNS": 1})
    with pytest.raises(LKHError, match="truncated") as error:
        lkh_runner.solve([good, bad], timeout_s=30.0)
    assert "fine" not in str(error.value)


@needs_elkai
def test_a_problem_file_without_dimension_crashes_elkai_and_only_the_child_dies():
    bad = LKHJob("truncated", "NAME : truncated\nTYPE : ATSP\n", {"RUNS": 1})
    with pytest.raises(LKHError, match="crashed with SIGSEGV while solving truncated"):
        lkh_runner.solve([bad], timeout_s=30.0)


@needs_elkai
def test_a_segfault_in_lkh_is_reported_with_its_signal():
    # elkai's in-memory reader crashes on any DEMAND_SECTION: the crash must stay in the child
    params = "PROBLEM_FILE = :stdin:\nRUNS = 1\nVEHICLES = 2\n"
    with pytest.raises(LKHError, match="crashed with SIGSEGV"):
        lkh_runner.run_elkai([(params, CVRP_WITH_DEMANDS)], timeout_s=30.0, names=["crash"])
    good = lkh_runner.tsplib_problem("square", "ATSP", SQUARE)
    assert len(lkh_runner.solve([LKHJob("square", good, {"RUNS": 1})], timeout_s=30.0)[0]) == 4


@needs_elkai
def test_a_run_past_its_allowance_is_killed():
    rng = np.random.default_rng(0)
    weights = rng.integers(1, 10_000, (400, 400))
    text = lkh_runner.tsplib_problem("slow", "ATSP", weights)
    with pytest.raises(LKHTimeout, match="ran past its 0.2 s allowance"):
        lkh_runner.solve([LKHJob("slow", text, {"RUNS": 5, "MAX_TRIALS": 10_000})], timeout_s=0.2)


def test_backend_says_which_lkh_runs():
    backend = lkh_runner.lkh_backend()
    assert backend.startswith("elkai 2.") or backend.startswith("LKH executable at ")


ADCVRP = """NAME : two
TYPE : ADCVRP
DIMENSION : 7
CAPACITY : 2
DISTANCE : 100
VEHICLES : 2
EDGE_WEIGHT_TYPE : EXPLICIT
EDGE_WEIGHT_FORMAT : FULL_MATRIX
EDGE_WEIGHT_SECTION
0 0 0 999 999 999 999
999 0 999 5 5 999 0
999 999 0 5 5 0 999
999 999 999 0 3 5 5
999 999 999 3 0 5 5
0 999 999 999 999 0 999
0 999 999 999 999 999 0
DEMAND_SECTION
1 0
2 0
3 0
4 1
5 1
6 0
7 0
DEPOT_SECTION
1
-1
EOF
"""


def adcvrp_job(seed: int) -> LKHJob:
    return LKHJob("two", ADCVRP, {"RUNS": 1, "SEED": seed})


@needs_elkai
def test_one_session_child_solves_many_adcvrp_problems():
    # elkai keeps state between calls (a second ADCVRP in one process crashed it): each call runs in a fork
    with lkh_runner.LKHSession() as session:
        session.start()
        child = session._child.pid
        for seed in (1, 2, 3):
            [tour] = session.solve([adcvrp_job(seed)], timeout_s=30.0)
            assert {4, 5} <= set(tour)
        assert session._child.pid == child


@needs_elkai
def test_a_session_survives_a_crash_and_a_timeout_in_the_same_child():
    rng = np.random.default_rng(0)
    slow = LKHJob("slow", lkh_runner.tsplib_problem("slow", "ATSP", rng.integers(1, 10_000, (400, 400))),
                  {"RUNS": 5, "MAX_TRIALS": 10_000})
    crash = LKHJob("truncated", "NAME : truncated\nTYPE : ATSP\n", {"RUNS": 1})
    good = LKHJob("square", lkh_runner.tsplib_problem("square", "ATSP", SQUARE), {"RUNS": 1})
    with lkh_runner.LKHSession() as session:
        session.start()
        child = session._child.pid
        with pytest.raises(LKHTimeout):
            session.solve([slow], timeout_s=0.2)
        with pytest.raises(LKHError, match="crashed with SIGSEGV while solving truncated"):
            session.solve([crash], timeout_s=30.0)
        assert len(session.solve([good], timeout_s=30.0)[0]) == 4
        assert session._child.pid == child
