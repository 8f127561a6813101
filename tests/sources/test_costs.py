"""Cost matrices: pair bookkeeping, agreement with single queries, parallel = serial, cache, unreachable pairs."""

import numpy as np
import pytest

from mrtpp.baselines.paths.visgraph import VisibilityGraphPlanner
from mrtpp.sources.costs import build_cost_matrices, ordered_pairs
from mrtpp.core.errors import InputError
from mrtpp.maps import PolygonMap, load_map
from mrtpp.methods.ovs import OVSPlanner
from mrtpp.sources.scenario import Instance, draw_instance


@pytest.fixture(scope="module")
def large():
    return load_map("large")


@pytest.fixture(scope="module")
def instance(large):
    return draw_instance(large, "T12R3", seed=11)


def test_ordered_pairs_cover_every_needed_pair():
    sources, targets = ordered_pairs(3, 4)
    pairs = set(zip(sources.tolist(), targets.tolist()))
    assert len(pairs) == len(sources) == 3 * 4 + 4 * 3 + 4 * 3
    assert all(s != t for s, t in pairs)
    assert not any(s < 3 and t < 3 for s, t in pairs)


def test_ovs_matrices_equal_single_queries(large, instance):
    m = build_cost_matrices(large, instance, "ovs", workers=1, cache_dir=None)
    planner = OVSPlanner(large)
    for i, robot in enumerate(instance.robots):
        for j, task in enumerate(instance.tasks):
            assert m.C_rt[i, j] == pytest.approx(planner.plan(robot, task).length_m, abs=1e-9)
            assert m.C_tr[j, i] == pytest.approx(planner.plan(task, robot).length_m, abs=1e-9)
    for j, a in enumerate(instance.tasks):
        for k, b in enumerate(instance.tasks):
            expected = 0.0 if j == k else planner.plan(a, b).length_m
            assert m.C_t[j, k] == pytest.approx(expected, abs=1e-9)


def test_exact_matrices_equal_single_queries_and_bound_ovs(large, instance):
    exact = build_cost_matrices(large, instance, "exact", workers=1, cache_dir=None)
    ovs = build_cost_matrices(large, instance, "ovs", workers=1, cache_dir=None)
    planner = VisibilityGraphPlanner(large)
    assert exact.C_rt[1, 5] == pytest.approx(planner.plan(instance.robots[1], instance.tasks[5]).length_m, rel=1e-9)
    for name in ("C_rt", "C_t", "C_tr"):
        assert (getattr(exact, name) <= getattr(ovs, name) + 1e-6).all()


def test_parallel_build_equals_serial(large, instance):
    serial = build_cost_matrices(large, instance, "ovs", workers=1, cache_dir=None)
    parallel = build_cost_matrices(large, instance, "ovs", workers=2, cache_dir=None)
    for name in ("C_rt", "C_t", "C_tr"):
        assert np.array_equal(getattr(serial, name), getattr(parallel, name))


def test_cache_returns_the_same_matrices(large, instance, tmp_path):
    seen = []
    first = build_cost_matrices(large, instance, "ovs", workers=1, cache_dir=tmp_path,
                                progress=lambda done, total: seen.append((done, total)))
    second = build_cost_matrices(large, instance, "ovs", workers=1, cache_dir=tmp_path)
    assert not first.cached and second.cached
    assert seen[-1] == (first.n_pairs, first.n_pairs)
    assert np.array_equal(first.C_t, second.C_t) and np.array_equal(first.C_rt, second.C_rt)
    moved = Instance(instance.name, instance.map_name, instance.robots, instance.tasks + 1.0)
    assert not build_cost_matrices(large, moved, "ovs", workers=1, cache_dir=tmp_path).cached


def test_unreachable_pair_is_an_error_naming_the_points():
    def box(x0, y0, x1, y1):
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float)

    courtyard = [box(30, 30, 70, 34), box(30, 66, 70, 70), box(30, 34, 34, 66), box(66, 34, 70, 66)]
    pmap = PolygonMap("courtyard", (0.0, 0.0, 100.0, 100.0), tuple(courtyard), (0.0, 0.0, 100.0, 100.0),
                      (90.0, 0.0, 100.0, 100.0), "test courtyard")
    inside = Instance("T2R1", "courtyard", np.array([[95.0, 10.0]]), np.array([[50.0, 50.0], [10.0, 10.0]]))
    with pytest.raises(InputError, match=r"no path from robot 0 \(95.00, 10.00\) to task 0 \(50.00, 50.00\)"):
        build_cost_matrices(pmap, inside, "exact", workers=1, cache_dir=None)


def test_reference_matrices_of_the_paper_example_equal_the_released_ones(shared_dir):
    import json

    from mrtpp.sources.scenario import load_instance

    pmap = load_map(shared_dir / "data/paper-large-map.json")
    instance = load_instance(shared_dir / "data/paper-example-T100R10.json")
    ours = build_cost_matrices(pmap, instance, "ovs", return_legs="reversed", workers=2, cache_dir=None)
    released = json.loads((shared_dir / "fixtures/auction/paper-example-T100R10-ovs.json").read_text())["costs"]
    for key, name in (("robot_task", "C_rt"), ("task_task", "C_t"), ("task_robot", "C_tr")):
        assert np.abs(np.asarray(released[key]) - getattr(ours, name)).max() <= 0.005 + 1e-9  # 2-decimal rounding
    planned = build_cost_matrices(pmap, instance, "ovs", workers=2, cache_dir=None)
    assert np.abs(planned.C_tr - ours.C_tr).max() > 1.0  # OVS is not symmetric: planned returns differ
