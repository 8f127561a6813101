"""A* and JPS (Fig. 3 baselines): optimal equal-cost cell paths, collision-free smoothed paths, time limit."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from mrtpp.baselines.paths.astar import AStarPlanner, AStarSearch
from mrtpp.baselines.paths.grid import default_resolution_m
from mrtpp.baselines.paths.grid_search import CHUNK_CELLS
from mrtpp.baselines.paths.jps import JPSPlanner, JPSSearch
from mrtpp.baselines.paths.visgraph import VisibilityGraphPlanner
from mrtpp.maps import load_map
from mrtpp.planning.check import ShapelyCollisionCheck

from map_queries import free_pairs

MOVES = [(0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, -1), (-1, 1)]


def _dijkstra_costs(free: np.ndarray, nx: int, ny: int, source: int) -> np.ndarray:
    """Independent reference: every shortest cell-path length from ``source`` (no corner cutting)."""
    grid = free.reshape(ny, nx).astype(bool)
    rows, cols, weights = [], [], []
    for r, c in zip(*np.nonzero(grid)):
        for dr, dc in MOVES:
            rr, cc = r + dr, c + dc
            if not (0 <= rr < ny and 0 <= cc < nx and grid[rr, cc]):
                continue
            if dr and dc and not (grid[r, cc] and grid[rr, c]):
                continue
            rows.append(r * nx + c)
            cols.append(rr * nx + cc)
            weights.append(math.sqrt(2.0) if dr and dc else 1.0)
    graph = coo_matrix((weights, (rows, cols)), shape=(nx * ny, nx * ny)).tocsr()
    return dijkstra(graph, indices=source)


def _assert_cell_path(cells: np.ndarray, free: np.ndarray, nx: int, start: int, goal: int) -> float:
    """Check a chain of neighbouring free cells without corner cutting; return its length in cells."""
    assert cells[0] == start and cells[-1] == goal
    length = 0.0
    for a, b in zip(cells[:-1], cells[1:]):
        ra, ca = divmod(int(a), nx)
        rb, cb = divmod(int(b), nx)
        dr, dc = rb - ra, cb - ca
        assert max(abs(dr), abs(dc)) == 1
        assert free[b]
        if dr and dc:
            assert free[ra * nx + cb] and free[rb * nx + ca], "diagonal cuts a corner"
        length += math.sqrt(2.0) if dr and dc else 1.0
    return length


def _random_grid(rng: np.random.Generator) -> tuple[np.ndarray, int, int]:
    nx, ny = (int(v) for v in rng.integers(4, 40, 2))
    grid = np.ones((ny, nx), dtype=np.uint8)
    if rng.random() < 0.5:
        grid[rng.random((ny, nx)) < rng.uniform(0.05, 0.45)] = 0
    else:
        for _ in range(int(rng.integers(2, 12))):
            r, c = rng.integers(0, ny), rng.integers(0, nx)
            grid[r:r + rng.integers(1, 9), c:c + rng.integers(1, 9)] = 0
    return grid.reshape(-1), nx, ny


def test_astar_and_jps_return_equal_optimal_costs_on_random_grids():
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(120):
        free, nx, ny = _random_grid(rng)
        cells = np.flatnonzero(free)
        if len(cells) < 2:
            continue
        astar, jps = AStarSearch(free, nx, ny), JPSSearch(free, nx, ny)
        for _ in range(4):
            start, goal = (int(v) for v in rng.choice(cells, 2, replace=False))
            reference = _dijkstra_costs(free, nx, ny, start)[goal]
            a, j = astar.search(start, goal), jps.search(start, goal)
            if not np.isfinite(reference):
                assert a is None and j is None
                continue
            checked += 1
            assert a[1] == pytest.approx(reference, abs=1e-9)
            assert j[1] == pytest.approx(a[1], abs=1e-9)
            assert _assert_cell_path(a[0], free, nx, start, goal) == pytest.approx(a[1], abs=1e-9)
            full = jps.expand(j[0])
            assert _assert_cell_path(full, free, nx, start, goal) == pytest.approx(j[1], abs=1e-9)
    assert checked > 200


@pytest.fixture(scope="module")
def small_planners():
    pmap = load_map("small")
    return pmap, {
        "astar": AStarPlanner(pmap, robot_radius_m=0.25, resolution_m=0.25),
        "jps": JPSPlanner(pmap, robot_radius_m=0.25, resolution_m=0.25),
        "exact": VisibilityGraphPlanner(pmap, robot_radius_m=0.25),
    }


def _check_against_exact(pmap, planners: dict, radius_m: float, n: int, seed: int) -> None:
    exact = planners["exact"]
    checker = ShapelyCollisionCheck(pmap, radius_m)
    starts, goals = free_pairs(exact.model, pmap, n, seed)
    solved = 0
    for start, goal in zip(starts, goals):
        best = exact.plan(start, goal)
        for name in ("astar", "jps"):
            path = planners[name].plan(start, goal)
            if best is None:
                assert path is None
                continue
            assert path is not None, f"{name} failed on a connected pair"
            np.testing.assert_array_equal(path.points[0], start)
            np.testing.assert_array_equal(path.points[-1], goal)
            assert checker.path_collision_free(path.points), f"{name} path collides"
            # Waypoints sit a margin e beyond the collision-polygon corners, so a free path may pass a
            # corner closer than exact's by at most 2e per corner it turns round.
            tolerance = 2.0 * exact.model.margin_m * (len(best.points) - 2) + 1e-9
            assert path.length_m >= best.length_m - tolerance
        solved += best is not None
    assert solved >= n // 4


def test_grid_planners_find_collision_free_paths_no_shorter_than_exact(small_planners):
    pmap, planners = small_planners
    _check_against_exact(pmap, planners, 0.25, 40, seed=3)


def test_grid_planners_on_the_papers_small_map(shared_dir):
    pmap = load_map(shared_dir / "data" / "paper-small-map.json")
    planners = {
        "astar": AStarPlanner(pmap, robot_radius_m=0.25, resolution_m=0.25),
        "jps": JPSPlanner(pmap, robot_radius_m=0.25, resolution_m=0.25),
        "exact": VisibilityGraphPlanner(pmap, robot_radius_m=0.25),
    }
    _check_against_exact(pmap, planners, 0.25, 40, seed=4)


def test_astar_and_jps_agree_on_map_queries(small_planners):
    pmap, planners = small_planners
    starts, goals = free_pairs(planners["exact"].model, pmap, 30, seed=5)
    for start, goal in zip(starts, goals):
        a = planners["astar"].cell_path(start, goal)
        j = planners["jps"].cell_path(start, goal)
        assert (a is None) == (j is None)
        if a is not None:
            assert j[1] == pytest.approx(a[1], abs=1e-9)
            assert j[0][0] == a[0][0] and j[0][-1] == a[0][-1]


def test_start_inside_a_collision_polygon_fails(small_planners):
    pmap, planners = small_planners
    inside = np.array(shapely.Polygon(pmap.obstacles[0]).representative_point().coords[0])
    free_point = free_pairs(planners["exact"].model, pmap, 1, seed=6)[0][0]
    for name in ("astar", "jps"):
        assert planners[name].plan(inside, free_point) is None
        assert planners[name].plan(free_point, inside) is None


def test_default_resolution_matches_the_papers_grids():
    assert default_resolution_m((0, 0, 32, 32), 0.25) == 0.25
    assert default_resolution_m((0, 0, 256, 256), 0.5) == 0.5
    assert default_resolution_m((0, 0, 6150, 4050), 2.5) == 5.0


def test_tiny_time_limit_makes_a_long_search_fail():
    pmap = load_map("medium")
    for cls in (AStarPlanner, JPSPlanner):
        unlimited = cls(pmap, robot_radius_m=0.5, resolution_m=0.5, time_limit_ms=1e9)
        starts, goals = free_pairs(unlimited.model, pmap, 60, seed=7)
        # The longest query needs several chunks of work, so the clock is read before it ends.
        order = np.argsort(-np.hypot(*(goals - starts).T))
        for k in order:
            if unlimited.plan(starts[k], goals[k]) is not None and unlimited.searcher.work_cells > CHUNK_CELLS:
                break
        else:
            pytest.fail("no query long enough to need two chunks")
        limited = cls(pmap, robot_radius_m=0.5, resolution_m=0.5, time_limit_ms=1e-6)
        assert limited.plan(starts[k], goals[k]) is None
        assert limited.cell_path(starts[k], goals[k], deadline_s=0.0) == "timeout"
