"""``mrtpp perf --inflation``: solves timed alone and beside a busy search, through the benchmark harness."""

from mrtpp.bench.inflation import measure_inflation
from mrtpp.costs import build_cost_matrices
from mrtpp.maps import load_map
from mrtpp.problem import Problem
from mrtpp.scenario import draw_instance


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
