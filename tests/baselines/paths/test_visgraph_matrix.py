"""The threaded exact matrix builder: the same lengths to the bit as a plain reference, for any thread count."""

import numpy as np
import pytest

from mrtpp.baselines.paths.visgraph import VisibilityGraphPlanner, _row_ranges, leg_lengths_kernel
from mrtpp.sources.costs import MatrixWork, build_cost_matrices
from mrtpp.maps.geometry import segments_hit_any_edge
from mrtpp.maps import load_map
from mrtpp.sources.scenario import derive_seed, draw_instance

SPECS = ("T50R5", "T200R20")


@pytest.fixture(scope="module")
def large():
    return load_map("large")


@pytest.fixture(scope="module")
def planner(large):
    return VisibilityGraphPlanner(large, robot_radius_m=2.5)


@pytest.fixture(scope="module", params=SPECS)
def instance(request, large):
    return draw_instance(large, request.param, derive_seed(large.name, request.param, 0), robot_radius_m=2.5)


def _reference_legs(planner, points, others):
    """Straight lengths by the shared batch test, both directions, in plain NumPy; inf where hidden."""
    m = planner.model
    rows, columns = (grid.ravel() for grid in np.meshgrid(np.arange(len(points)), np.arange(len(others)),
                                                        indexing="ij"))
    starts, ends = points[rows], others[columns]
    geometry = (m.edge_start, m.edge_end, m.obstacle_bbox, m.obstacle_edge_offsets)
    visible = ~segments_hit_any_edge(starts, ends, *geometry) | ~segments_hit_any_edge(ends, starts, *geometry)
    dx, dy = ends[:, 0] - starts[:, 0], ends[:, 1] - starts[:, 1]
    return np.where(visible, np.sqrt(dx * dx + dy * dy), np.inf).reshape(len(points), len(others))


def _reference_lengths(planner, points):
    """All pairs by the textbook rule: the straight length if free, else min over u, v of first + D + last."""
    first = _reference_legs(planner, points, planner.nodes)
    to_nodes = np.vstack([(first[a:a + 20, :, None] + planner.node_dist[None]).min(axis=1)
                          for a in range(0, len(points), 20)])
    via = np.vstack([(to_nodes[a:a + 20, None, :] + first[None, :, :]).min(axis=2)
                     for a in range(0, len(points), 20)])
    direct = _reference_legs(planner, points, points)
    lengths = np.where(direct < np.inf, direct, via)
    free = planner.model.points_free(points)
    lengths[~free, :] = np.inf
    lengths[:, ~free] = np.inf
    lengths[~(lengths < np.inf)] = np.nan
    return lengths


def _same_bits(a, b):
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_length_matrix_equals_the_reference_bit_for_bit(planner, instance, threads):
    points = instance.points
    reference = _reference_lengths(planner, points)
    assert _same_bits(planner.length_matrix(points, points, threads=threads), reference)
    legs = planner.node_legs(points)
    blocks = [planner.length_matrix(points[a:a + 17], points, target_legs=legs, threads=threads)
              for a in range(0, len(points), 17)]
    assert _same_bits(np.vstack(blocks), reference)


def test_grazing_segments_get_the_shared_tests_answer(planner):
    m = planner.model
    rng = np.random.default_rng(5)
    vertices = m.edge_start[rng.choice(len(m.edge_start), 60, replace=False)]
    # Points on the lines of edges: segments through them run along or just past polygon sides.
    along = m.edge_start + (m.edge_end - m.edge_start) * rng.choice([-0.5, 0.5, 1.5], len(m.edge_start))[:, None]
    points = np.ascontiguousarray(np.vstack([vertices, along[:80], m.waypoints[:60], planner.nodes[:40]]))
    geometry = (m.edge_start, m.edge_end, m.obstacle_bbox, m.obstacle_edge_offsets)
    reference = _reference_legs(planner, points, points)
    assert np.isfinite(reference).any() and not np.isfinite(reference).all()
    assert _same_bits(leg_lengths_kernel(points, points, True, *geometry), reference)
    assert _same_bits(leg_lengths_kernel(points, points[::-1].copy(), False, *geometry), reference[:, ::-1])


def test_cost_matrices_do_not_depend_on_workers(large, planner, instance):
    reference = _reference_lengths(planner, instance.points)
    R = len(instance.robots)
    expected_t = reference[R:, R:].copy()
    np.fill_diagonal(expected_t, 0.0)
    for workers in (1, 2):
        built = build_cost_matrices(large, instance, "exact", workers=workers, cache_dir=None)
        assert _same_bits(built.C_rt, reference[:R, R:])
        assert _same_bits(built.C_t, expected_t)
        assert _same_bits(built.C_tr, reference[R:, :R])


class _Recorder:
    """A batch planner stub that records the arguments of its ``length_matrix`` calls."""

    def __init__(self, takes_threads: bool) -> None:
        self.calls = []
        self.length_matrix = self._threaded if takes_threads else self._plain

    def _threaded(self, sources, targets, target_legs=None, threads=1):
        self.calls.append(threads)
        return np.zeros((len(sources), len(targets)))

    def _plain(self, sources, targets, target_legs=None):
        self.calls.append(None)
        return np.zeros((len(sources), len(targets)))

    def node_legs(self, points):
        return np.zeros((len(points), 0))


@pytest.mark.parametrize("takes_threads,blocks,expected", [(True, False, 3), (True, True, 1), (False, False, None)])
def test_one_block_gets_the_workers_as_threads_and_blocks_get_one(takes_threads, blocks, expected):
    stub = _Recorder(takes_threads)
    MatrixWork.prepare(stub, np.arange(12.0).reshape(6, 2), 2, True, blocks=blocks, threads=3).rows(0, 6)
    assert stub.calls == [expected]


@pytest.mark.parametrize("rows,columns,triangle,threads", [(0, 5, False, 2), (1, 1, True, 4), (7, 7, True, 1),
                                                           (5500, 5500, True, 2), (5500, 216, False, 3)])
def test_row_ranges_cover_every_row_once_with_balanced_work(rows, columns, triangle, threads):
    ranges = _row_ranges(rows, columns, triangle, threads)
    covered = [i for a, b in ranges for i in range(a, b)]
    assert covered == list(range(rows))
    if rows >= 100 and threads > 1:
        work = [sum(columns - i if triangle else 1 for i in range(a, b)) for a, b in ranges]
        assert len(ranges) >= 4 * threads and max(work) <= 2 * sum(work) / len(ranges)
