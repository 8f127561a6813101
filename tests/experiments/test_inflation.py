"""``mrtpp perf --inflation``: solves timed alone and beside a busy search, through the benchmark harness."""

import numpy as np

from mrtpp.experiments.inflation import inflation_lines, measure_inflation
from mrtpp.sources.costs import build_cost_matrices
from mrtpp.maps import load_map
from mrtpp.perf.workloads import perf_problem
from mrtpp.core.problem import Problem
from mrtpp.sources.scenario import draw_instance


def test_every_solver_is_timed_alone_and_beside():
    pmap = load_map("large")
    instance = draw_instance(pmap, "T12R3", 5)
    matrices = build_cost_matrices(pmap, instance, "exact", workers=1, cache_dir=None)
    problem = Problem.from_matrices("T12R3", instance.robots, instance.tasks, matrices.C_rt, matrices.C_t,
                                    matrices.C_tr)
    result = measure_inflation(problem, repetitions=1, solvers=("auction", "lrca"))
    assert set(result) == {"auction", "lrca"}
    for figures in result.values():
        assert figures["alone_s"] > 0 and figures["beside_s"] > 0
        assert abs(figures["ratio"] - figures["beside_s"] / figures["alone_s"]) < 1e-12


def test_the_perf_problem_does_not_depend_on_the_workers_and_each_solver_gets_a_line():
    problem, again = perf_problem("T5R2"), perf_problem("T5R2", workers=1)
    assert problem.name == "T5R2" and problem.map == "large" and problem.n_robots == 2
    assert all(np.array_equal(getattr(problem, m), getattr(again, m)) for m in ("C_rt", "C_t", "C_tr"))
    lines = inflation_lines({"auction": {"alone_s": 0.001, "beside_s": 0.0025, "ratio": 2.5}})
    assert lines == ["auction: 1.00 ms alone, 2.50 ms beside ortools-minmax: 2.50x (medians of 5, interleaved)"]
