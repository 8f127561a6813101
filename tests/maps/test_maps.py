"""Polygon maps: format round trip, validation messages, the built-in maps and the occupancy grid."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import shapely
from scipy import ndimage
from shapely.geometry import Polygon

from mrtpp.core import registry
from mrtpp.experiments.paths import draw_pairs
from mrtpp.core.errors import InputError
from mrtpp.maps.geometry import convex_vertices
from mrtpp.maps import (
    BUILTIN_SEEDS,
    MAPS_DIR,
    ROBOT_RADIUS_M,
    PolygonMap,
    builtin_map_names,
    covered_fraction,
    free_area_fraction,
    free_space_pieces,
    inflated_obstacles,
    generate_map,
    load_map,
    map_from_dict,
    map_to_dict,
    rasterise,
    save_map,
)

SQUARE = [[1, 1], [2, 1], [2, 2], [1, 2]]


def collision_offset_m(robot_radius_m: float) -> float:
    """c = r + 2e with e = min(r/5, 1.2) (docs/reference-mode.md, 'Collision model')."""
    return robot_radius_m + 2.0 * min(robot_radius_m / 5.0, 1.2)


def valid_doc(**changes) -> dict:
    doc = {"format": "mrtpp-map/1", "name": "t", "bounds": [0, 0, 10, 10],
           "obstacles": [SQUARE, [[4, 4], [6, 4], [6, 6], [4, 6]]],
           "task_area": [0, 0, 8, 10], "depot_area": [8.5, 1, 9.5, 9]}
    doc.update(changes)
    return doc


def write(tmp_path: Path, content: str | dict, name: str = "bad.json") -> Path:
    path = tmp_path / name
    path.write_text(content if isinstance(content, str) else json.dumps(content))
    return path


def polygons(pmap: PolygonMap) -> list[Polygon]:
    return [Polygon(o) for o in pmap.obstacles]


def min_gap_m(pmap: PolygonMap) -> float:
    polys = np.array(polygons(pmap))
    d = shapely.distance(polys[:, None], polys[None, :])
    return float(d[~np.eye(len(polys), dtype=bool)].min())


def boundary_clearance_m(pmap: PolygonMap) -> float:
    """Smallest distance from an obstacle to the edge of the bounds."""
    return float(shapely.distance(np.array(polygons(pmap)), shapely.box(*pmap.bounds).exterior).min())


# ---------------------------------------------------------------------------------------------------
# Format


def test_round_trip_keeps_every_field(tmp_path):
    pmap = map_from_dict(valid_doc(), "t.json")
    save_map(pmap, tmp_path / "out" / "m.json")
    again = load_map(tmp_path / "out" / "m.json")
    assert again == pmap
    assert again.source == str(tmp_path / "out" / "m.json")
    assert map_to_dict(again) == map_to_dict(pmap)
    assert again.depot_area == (8.5, 1.0, 9.5, 9.0)
    assert again.task_area == (0.0, 0.0, 8.0, 10.0)
    assert all(o.dtype == np.float64 and o.shape == (4, 2) for o in again.obstacles)


def test_optional_areas_and_closing_vertex():
    doc = valid_doc(obstacles=[SQUARE + [SQUARE[0]], [[4, 4], [6, 4], [6, 4], [6, 6], [4, 6]]])
    del doc["task_area"], doc["depot_area"]
    pmap = map_from_dict(doc, "t.json")
    assert pmap.task_area == pmap.bounds and pmap.depot_area is None
    np.testing.assert_array_equal(pmap.obstacles[0], np.array(SQUARE))
    np.testing.assert_array_equal(pmap.obstacles[1], [[4, 4], [6, 4], [6, 6], [4, 6]])
    assert "depot_area" not in map_to_dict(pmap)


def test_obstacles_are_read_only():
    pmap = map_from_dict(valid_doc(), "t.json")
    with pytest.raises(ValueError):
        pmap.obstacles[0][0, 0] = 5.0


def test_touching_obstacles_are_allowed():
    doc = valid_doc(obstacles=[SQUARE, [[2, 1], [3, 1], [3, 2], [2, 2]], [[0, 0], [1, 0], [1, 1]]])
    assert len(map_from_dict(doc, "t.json").obstacles) == 3


def test_measures_on_a_hand_made_map():
    pmap = map_from_dict(valid_doc(task_area=[0, 0, 10, 10]), "t.json")
    assert covered_fraction(pmap) == pytest.approx(5.0 / 100.0)
    assert free_area_fraction(pmap) == pytest.approx(0.95)


@pytest.mark.parametrize("name", ["large", "medium", "small"])
def test_paper_maps_load(shared_dir, name):
    pmap = load_map(shared_dir / "data" / f"paper-{name}-map.json")
    assert pmap.name == f"paper-{name}"
    assert all(len(o) >= 3 for o in pmap.obstacles)


def test_paper_large_map_matches_its_description(shared_dir):
    pmap = load_map(shared_dir / "data" / "paper-large-map.json")
    assert len(pmap.obstacles) == 50
    assert sum(not convex_vertices(o).all() for o in pmap.obstacles) == 9
    assert covered_fraction(pmap) == pytest.approx(0.17, abs=0.005)


# ---------------------------------------------------------------------------------------------------
# Validation: every error is one line naming the file and the item


BAD_DOCUMENTS = [
    (valid_doc(format="mrtpp-map/2"), "unknown format 'mrtpp-map/2'"),
    ({k: v for k, v in valid_doc().items() if k != "format"}, "missing key 'format'"),
    (valid_doc(colour="red"), "unknown key 'colour'"),
    ({k: v for k, v in valid_doc().items() if k != "bounds"}, "missing key 'bounds'"),
    ({k: v for k, v in valid_doc().items() if k != "obstacles"}, "missing key 'obstacles'"),
    (valid_doc(name=""), "name must be a non-empty string"),
    (valid_doc(bounds=[0, 0, 10]), "bounds must be 4 numbers"),
    (valid_doc(bounds=[0, 0, -1, 10]), "bounds must have xmin < xmax"),
    (valid_doc(obstacles=[SQUARE, [[1, 1], [2, 1]]]), "obstacle 1 has fewer than 3 distinct vertices"),
    (valid_doc(obstacles=[[[1, 1], [2, 1], [1, 1], [2, 1]]]), "obstacle 0 has fewer than 3 distinct"),
    (valid_doc(obstacles=[SQUARE, [[1, 1], [2, "a"], [2, 2]]]), "obstacle 1 vertex 1 is not a pair"),
    (valid_doc(obstacles=[[[1, 1], [2, 1], [2, True]]]), "obstacle 0 vertex 2 is not a pair of numbers"),
    (valid_doc(obstacles=[[[1, 1], [2, 1, 3], [2, 2]]]), "obstacle 0 vertex 1 is not a pair of numbers"),
    (valid_doc(obstacles=[[[1, 1], [3, 1], [5, 1]]]), "obstacle 0 has zero area (its vertices are"),
    (valid_doc(obstacles=[SQUARE, [[5, 5], [7, 7], [7, 5], [5, 7]]]), "obstacle 1 is self-intersecting"),
    (valid_doc(obstacles=[[[5, 5], [8, 8], [8, 5], [5, 6]]]), "obstacle 0 is self-intersecting"),
    (valid_doc(obstacles=[SQUARE, [[9, 9], [11, 9], [11, 11]]]), "obstacle 1 lies outside bounds"),
    (valid_doc(obstacles=[SQUARE, [[7, 7], [8, 7], [8, 8]], [[1.5, 1.5], [3, 1.5], [3, 3]]]),
     "obstacles 0 and 2 overlap"),
    (valid_doc(obstacles=[[[0, 0], [5, 0], [5, 5], [0, 5]], SQUARE]), "obstacles 0 and 1 overlap"),
    (valid_doc(task_area=[0, 0, 11, 10]), "task_area [0.0, 0.0, 11.0, 10.0] lies outside bounds"),
    (valid_doc(depot_area=[9, -1, 10, 5]), "depot_area [9.0, -1.0, 10.0, 5.0] lies outside bounds"),
    (valid_doc(depot_area=[9, 5, 9, 6]), "depot_area must have xmin < xmax"),
    (valid_doc(obstacles={"a": SQUARE}), "obstacles must be a list"),
    ([1, 2], "a map must be a JSON object"),
]


@pytest.mark.parametrize("doc, message", BAD_DOCUMENTS)
def test_bad_documents_name_file_and_item(tmp_path, doc, message):
    path = write(tmp_path, doc)
    with pytest.raises(InputError) as caught:
        load_map(path)
    text = str(caught.value)
    assert text.startswith(f"{path}: ")
    assert message in text
    assert "\n" not in text


@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity"])
def test_non_finite_coordinates(tmp_path, token):
    path = write(tmp_path, json.dumps(valid_doc()).replace("[2, 2]", f"[2, {token}]", 1))
    with pytest.raises(InputError, match=r"obstacle 0 vertex 2 has a non-finite coordinate"):
        load_map(path)
    text = json.dumps(valid_doc()).replace("[0, 0, 10, 10]", f"[0, 0, {token}, 10]")
    path = write(tmp_path, text, "b.json")
    with pytest.raises(InputError, match=r"b\.json: bounds has a non-finite coordinate"):
        load_map(path)


def test_malformed_json(tmp_path):
    path = write(tmp_path, '{"format": "mrtpp-map/1", "name": ')
    pattern = rf"^{re.escape(str(path))}: malformed JSON \(.* line 1 column \d+\)$"
    with pytest.raises(InputError, match=pattern):
        load_map(path)


def test_missing_file_and_unknown_kind(tmp_path):
    with pytest.raises(InputError, match="no such map file or built-in map"):
        load_map(tmp_path / "nope.json")
    with pytest.raises(InputError, match="no such map file or built-in map .built-in: large, medium, small"):
        load_map("huge")
    with pytest.raises(InputError, match="unknown map kind 'huge'"):
        generate_map("huge", 1)


# ---------------------------------------------------------------------------------------------------
# The generator and the built-in maps


@pytest.fixture(scope="module")
def builtin() -> dict[str, PolygonMap]:
    return {name: load_map(name) for name in builtin_map_names()}


def test_builtin_maps_come_from_their_files(builtin):
    for name, pmap in builtin.items():
        assert pmap.name == name
        assert pmap.source == f"built-in {name}"
        assert load_map(MAPS_DIR / f"{name}.json") == pmap


@pytest.mark.parametrize("name", ["large", "medium", "small"])
def test_generator_reproduces_the_builtin_files(builtin, name):
    generated = generate_map(name)
    assert generated == builtin[name]
    assert generate_map(name, BUILTIN_SEEDS[name]) == generated
    assert generate_map(name, BUILTIN_SEEDS[name] + 1) != generated


def test_generated_maps_pass_validation(tmp_path):
    for name in ("large", "medium", "small"):
        pmap = generate_map(name, 11)
        save_map(pmap, tmp_path / f"{name}.json")
        assert load_map(tmp_path / f"{name}.json") == pmap
        radius_m = ROBOT_RADIUS_M[name]
        assert free_space_pieces(pmap, collision_offset_m(radius_m)) == 1
    assert boundary_clearance_m(generate_map("medium", 11)) >= 4.0
    assert boundary_clearance_m(generate_map("small", 11)) >= 2.0


def check_large(pmap: PolygonMap) -> None:
    assert pmap.bounds == (0.0, 0.0, 6150.0, 4050.0)
    assert pmap.task_area == (0.0, 0.0, 6000.0, 4000.0)
    assert pmap.depot_area == (6050.0, 125.0, 6100.0, 3875.0)
    assert len(pmap.obstacles) == 50
    assert sum(not convex_vertices(o).all() for o in pmap.obstacles) == 9
    for o in pmap.obstacles:
        edges = np.roll(o, -1, axis=0) - o
        assert np.all((edges[:, 0] == 0) | (edges[:, 1] == 0)), "obstacles are rectilinear"
    assert 0.16 <= covered_fraction(pmap) <= 0.18
    assert min_gap_m(pmap) >= 100.0
    task = shapely.box(*pmap.task_area).buffer(-40.0)
    assert all(task.covers(p) for p in polygons(pmap))
    assert free_space_pieces(pmap, collision_offset_m(ROBOT_RADIUS_M["large"])) == 1


def test_builtin_large_meets_its_spec(builtin):
    check_large(builtin["large"])


def test_large_spec_holds_for_other_seeds():
    for seed in (1, 2):
        check_large(generate_map("large", seed))


def test_builtin_medium_meets_its_spec(builtin):
    pmap = builtin["medium"]
    assert pmap.bounds == (0.0, 0.0, 256.0, 256.0) and pmap.depot_area is None
    assert len(pmap.obstacles) == 10, "as many as on the paper's medium map"
    assert 0.38 <= covered_fraction(pmap) <= 0.42
    polys = polygons(pmap)
    solidity = np.array([p.area / p.convex_hull.area for p in polys])
    assert np.mean(solidity) <= 0.8, "strongly concave (the paper's medium map: 0.81)"
    assert np.mean(solidity < 0.9) >= 0.8
    assert any(not np.all(np.any(np.roll(o, -1, axis=0) == o, axis=1)) for o in pmap.obstacles), \
        "has diagonal edges"
    vertices = np.concatenate(pmap.obstacles)
    assert np.all(vertices * 2 == np.round(vertices * 2)), "vertices on the 0.5 m grid"
    assert min_gap_m(pmap) >= 8.0
    assert boundary_clearance_m(pmap) >= 4.0, "no obstacle touches the bounds"
    for offset_m in (collision_offset_m(ROBOT_RADIUS_M["medium"]), 2.0):
        assert free_space_pieces(pmap, offset_m) == 1


def test_builtin_small_meets_its_spec(builtin):
    pmap = builtin["small"]
    assert pmap.bounds == (0.0, 0.0, 32.0, 32.0)
    assert 0.08 <= covered_fraction(pmap) <= 0.2
    corners = np.concatenate(pmap.obstacles)
    assert np.all(corners == np.round(corners)), "walls on the 1 m grid"
    assert sum(not convex_vertices(o).all() for o in pmap.obstacles) >= 2, "joined walls"
    assert min_gap_m(pmap) >= 2.0, "wall systems and furniture stand apart, not touching"
    assert boundary_clearance_m(pmap) >= 2.0, "no wall touches the bounds"
    for radius_m in (ROBOT_RADIUS_M["small"], 0.5):
        assert free_space_pieces(pmap, collision_offset_m(radius_m)) == 1


def test_paper_small_and_medium_maps_have_closed_rooms(shared_dir):
    """Unlike ours, the paper's maps have free pockets no path reaches (documented difference)."""
    for name in ("medium", "small"):
        pmap = load_map(shared_dir / "data" / f"paper-{name}-map.json")
        assert free_space_pieces(pmap, collision_offset_m(ROBOT_RADIUS_M[name])) > 1


@pytest.mark.parametrize("name", ["medium", "small"])
def test_ovs_rarely_fails_on_the_builtin_maps(builtin, name):
    """The Fig. 3 pairs of the path experiment: OVS finds a path for at least 99.5% of them."""
    pmap, radius_m = builtin[name], ROBOT_RADIUS_M[name]
    exact = registry.path_planner("exact")(pmap, robot_radius_m=radius_m)
    starts, goals, _ = draw_pairs(pmap, exact.model, exact, 1000, 0, name)
    lengths = registry.path_planner("ovs")(pmap, robot_radius_m=radius_m).plan_lengths(starts, goals)
    assert np.isnan(lengths).sum() <= 5


@pytest.mark.parametrize("name, resolution_m", [("large", 5.0), ("medium", 0.5), ("small", 0.25)])
def test_builtin_grids_are_connected_at_the_fig3_resolutions(builtin, name, resolution_m):
    grid = rasterise(builtin[name], resolution_m, collision_offset_m(ROBOT_RADIUS_M[name]))
    _, pieces = ndimage.label(~grid.blocked)
    assert pieces == 1


# ---------------------------------------------------------------------------------------------------
# Occupancy grid


def grid_map(obstacles, bounds=(0, 0, 4, 4)) -> PolygonMap:
    return map_from_dict({"format": "mrtpp-map/1", "name": "g", "bounds": list(bounds),
                          "obstacles": obstacles}, "g.json")


def test_rasterise_blocks_cells_touching_the_obstacle():
    grid = rasterise(grid_map([SQUARE]), 1.0, 0.0)
    assert grid.blocked.shape == (4, 4)
    expected = np.zeros((4, 4), dtype=bool)
    expected[0:3, 0:3] = True  # the square [1, 2]^2 touches the closed cells of rows/cols 0..2
    np.testing.assert_array_equal(grid.blocked, expected)


def test_rasterise_inflation_and_strict_miss():
    grid = rasterise(grid_map([SQUARE]), 1.0, 0.5)  # [0.5, 2.5]^2 overlaps rows/cols 0..2 only
    expected = np.zeros((4, 4), dtype=bool)
    expected[0:3, 0:3] = True
    np.testing.assert_array_equal(grid.blocked, expected)
    fine = rasterise(grid_map([SQUARE]), 0.5, 0.0)  # [1, 2]^2 with 0.5 m cells: cols 1..4
    assert fine.blocked.shape == (8, 8)
    assert np.array_equal(np.argwhere(fine.blocked.any(axis=0)).ravel(), np.arange(1, 5))
    offset = rasterise(grid_map([[[1.1, 1.1], [1.9, 1.1], [1.9, 1.9], [1.1, 1.9]]]), 1.0, 0.0)
    assert offset.blocked.sum() == 1 and offset.blocked[1, 1]


def test_rasterise_mitred_corner_and_triangle():
    tri = grid_map([[[0.5, 0.5], [3.5, 0.5], [0.5, 3.5]]])
    grid = rasterise(tri, 1.0, 0.0)
    # Hypotenuse x + y = 4: cell (row r, col c) is touched when its lower-left corner has c + r <= 4.
    rows, cols = np.indices((4, 4))
    np.testing.assert_array_equal(grid.blocked, rows + cols <= 4)
    corner = rasterise(grid_map([[[2, 2], [3, 2], [3, 3], [2, 3]]], bounds=(0, 0, 8, 8)), 1.0, 1.0)
    assert corner.blocked[0:5, 0:5].all() and corner.blocked.sum() == 25  # mitre: a 3 x 3 m square


def test_rasterise_partial_last_cell_and_coordinates():
    pmap = grid_map([[[4.5, 0.5], [5.2, 0.5], [5.2, 1.5]]], bounds=(0, 0, 5.2, 2))
    grid = rasterise(pmap, 1.0, 0.0)
    assert grid.blocked.shape == (2, 6)
    assert grid.blocked[:, 4:].all() and not grid.blocked[:, :3].any()
    cells = grid.world_to_cell(np.array([[0.0, 0.0], [0.99, 1.5], [6.5, 2.0], [-0.1, 0.5]]))
    np.testing.assert_array_equal(cells, [[0, 0], [1, 0], [1, 6], [0, -1]])
    np.testing.assert_array_equal(grid.inside(cells), [True, True, False, False])
    np.testing.assert_allclose(grid.cell_to_world(np.array([[1, 3]])), [[3.5, 1.5]])
    square = rasterise(grid_map([SQUARE]), 1.0, 0.0)
    np.testing.assert_array_equal(square.world_to_cell(np.array([4.0, 4.0])), [3, 3])


def test_inflation_fills_a_notch_narrower_than_twice_the_offset():
    u_shape = [[10, 10], [15, 10], [15, 15], [13, 15], [13, 11], [12, 11], [12, 15], [10, 15]]
    pmap = grid_map([u_shape], bounds=(0, 0, 30, 30))
    inflated = inflated_obstacles(pmap, 1.0)[0]
    assert inflated.is_valid and inflated.area == pytest.approx(49.0)  # the 7 x 7 m square
    wide = inflated_obstacles(pmap, 0.25)[0]
    assert wide.is_valid and wide.area == pytest.approx(Polygon(u_shape).buffer(
        0.25, join_style="mitre").area)
    assert free_space_pieces(pmap, 1.0) == 1
