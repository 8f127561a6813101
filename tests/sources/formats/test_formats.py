"""mrtpp.sources.formats: TSPLIB and mTSP files as problems, the shipped literature instances, and bad input.

The expected distances are computed here from the definitions of TSPLIB 95 (and its FAQ for GEO), pair
by pair with :mod:`math`, from coordinates the tests read out of the files themselves; the small
TSPLIB files are in ``tests/data/formats/``.
"""

import gzip
import json
import math
import shutil

import numpy as np
import pytest

from mrtpp.core.bounds import lower_bound_m, lower_bounds
from mrtpp.core.errors import InputError
from mrtpp.sources.formats import (
    best_published,
    convert,
    instance_format,
    literature_instance,
    literature_instances,
    literature_problem,
    read_instance,
)
from mrtpp.sources.formats.literature import BEST_PUBLISHED, LITERATURE_DIR
from mrtpp.core.problem import PROBLEM_FORMAT, Solution, evaluate, load_problem


@pytest.fixture
def formats_dir(test_data):
    return test_data / "formats"


def coordinates(path):
    """``{id: (x, y)}`` of a TSPLIB file's NODE_COORD_SECTION, read independently of the reader."""
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip() == "NODE_COORD_SECTION") + 1
    rows = [line.split() for line in lines[start:] if line.strip() and line.strip() != "EOF"]
    return {int(row[0]): (float(row[1]), float(row[2])) for row in rows}


def node_matrix(problem):
    """The ``(n, n)`` node distances of a problem with one robot at node 1 and nodes 2..n as tasks."""
    n = problem.n_tasks + 1
    matrix = np.zeros((n, n))
    matrix[0, 1:] = problem.C_rt[0]
    matrix[1:, 0] = problem.C_tr[:, 0]
    matrix[1:, 1:] = problem.C_t
    return matrix


def euc_2d(a, b):
    return int(math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) + 0.5)


def ceil_2d(a, b):
    return math.ceil(math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2))


def att(a, b):
    r = math.sqrt(((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) / 10.0)
    t = int(r + 0.5)
    return t + 1 if t < r else t


def geo_radians(value):
    degrees = int(value)
    return 3.141592 * (degrees + 5.0 * (value - degrees) / 3.0) / 180.0


def geo(a, b):
    lat_a, lon_a, lat_b, lon_b = map(geo_radians, (a[0], a[1], b[0], b[1]))
    q1, q2, q3 = math.cos(lon_a - lon_b), math.cos(lat_a - lat_b), math.cos(lat_a + lat_b)
    return int(6378.388 * math.acos(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3)) + 1.0)


@pytest.mark.parametrize("file, distance", [("euc5.tsp", euc_2d), ("ceil5.tsp", ceil_2d), ("att5.tsp", att),
                                            ("geo5.tsp", geo)])
def test_coordinate_types_give_tsplibs_distances(formats_dir, file, distance):
    points = coordinates(formats_dir / file)
    expected = np.array([[0 if a == b else distance(points[a], points[b]) for b in sorted(points)]
                         for a in sorted(points)])
    problem = read_instance(formats_dir / file, robots=1)
    np.testing.assert_array_equal(node_matrix(problem), expected)
    np.testing.assert_array_equal(problem.robots, [points[1]])
    np.testing.assert_array_equal(problem.tasks, [points[node] for node in range(2, len(points) + 1)])


def test_the_files_exercise_the_rounding(formats_dir):
    """The fixtures are chosen so that each rule of the definitions changes some distance."""
    points = coordinates(formats_dir / "euc5.tsp")
    pairs = [(points[a], points[b]) for a in points for b in points if a < b]
    assert any(euc_2d(a, b) != ceil_2d(a, b) for a, b in pairs)
    assert any(euc_2d(a, b) != math.dist(a, b) for a, b in pairs)
    att_points = coordinates(formats_dir / "att5.tsp")
    assert any(att(a, b) != int(math.dist(a, b) / math.sqrt(10) + 0.5) for a in att_points.values()
               for b in att_points.values())  # rounded up after rounding to the nearest
    geo_values = [value for point in coordinates(formats_dir / "geo5.tsp").values() for value in point]
    assert any(abs(value) % 1 >= 0.5 for value in geo_values)  # truncating and rounding the degrees differ
    assert any(value < 0 for value in geo_values)  # truncating towards zero and flooring differ


@pytest.mark.parametrize("file", ["euc5.tsp", "ceil5.tsp"])
def test_real_distances_leave_out_the_rounding(formats_dir, file):
    points = coordinates(formats_dir / file)
    expected = np.array([[math.dist(points[a], points[b]) for b in sorted(points)] for a in sorted(points)])
    np.testing.assert_allclose(node_matrix(read_instance(formats_dir / file, robots=1, real_distances=True)),
                               expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("file", ["att5.tsp", "geo5.tsp", "lowdiag5.tsp"])
def test_real_distances_are_refused_where_tsplib_defines_none(formats_dir, file):
    with pytest.raises(InputError, match=r"real distances are defined for EDGE_WEIGHT_TYPE EUC_2D or CEIL_2D"):
        read_instance(formats_dir / file, robots=1, real_distances=True)


def test_full_matrix_keeps_asymmetry_and_ignores_the_diagonal(formats_dir):
    expected = np.array([[0, 3, 5, 9], [4, 0, 2, 7], [6, 1, 0, 8], [5, 9, 3, 0]])  # the file, diagonal 9999
    problem = read_instance(formats_dir / "full4.atsp", robots=1)
    np.testing.assert_array_equal(node_matrix(problem), expected)
    assert problem.robots.shape == (1, 2) and problem.tasks.shape == (3, 2)
    assert np.isfinite(problem.robots).all() and np.isfinite(problem.tasks).all()


def test_lower_diag_row_with_display_coordinates(formats_dir):
    expected = np.array([[0, 3, 4, 6, 8], [3, 0, 5, 2, 9], [4, 5, 0, 7, 1], [6, 2, 7, 0, 3], [8, 9, 1, 3, 0]])
    problem = read_instance(formats_dir / "lowdiag5.tsp", robots=1)
    np.testing.assert_array_equal(node_matrix(problem), expected)
    np.testing.assert_array_equal(problem.robots, [[0, 0]])
    np.testing.assert_array_equal(problem.tasks, [[3, 0], [0, 4], [5, 1], [7, 3]])


def layout_numbers(matrix, layout):
    """The numbers of ``matrix`` in a TSPLIB layout, by TSPLIB's description of each."""
    n = len(matrix)
    if layout == "FULL_MATRIX":
        return [matrix[i][j] for i in range(n) for j in range(n)]
    diagonal = "_DIAG_" in layout
    upper = layout.startswith("UPPER")
    by_row = layout.endswith("ROW")
    cells = []
    for outer in range(n):
        for inner in range(n):
            i, j = (outer, inner) if by_row else (inner, outer)
            if (i < j if upper else i > j) or (diagonal and i == j):
                cells.append(matrix[i][j])
    return cells


@pytest.mark.parametrize("layout", ["FULL_MATRIX", "UPPER_ROW", "LOWER_ROW", "UPPER_DIAG_ROW", "LOWER_DIAG_ROW",
                                    "UPPER_COL", "LOWER_COL", "UPPER_DIAG_COL", "LOWER_DIAG_COL"])
def test_every_explicit_layout(tmp_path, layout):
    matrix = [[0, 12, 7, 30, 4], [12, 0, 9, 15, 21], [7, 9, 0, 5, 16], [30, 15, 5, 0, 11], [4, 21, 16, 11, 0]]
    numbers = layout_numbers(matrix, layout)
    lines = [" ".join(str(v) for v in numbers[k:k + 3]) for k in range(0, len(numbers), 3)]  # wrapped anyhow
    path = tmp_path / f"{layout.lower()}.tsp"
    path.write_text("\n".join(["NAME: layout", "TYPE: TSP", "DIMENSION: 5", "EDGE_WEIGHT_TYPE: EXPLICIT",
                               f"EDGE_WEIGHT_FORMAT: {layout}", "EDGE_WEIGHT_SECTION", *lines, "EOF", ""]))
    np.testing.assert_array_equal(node_matrix(read_instance(path, robots=1)), matrix)


@pytest.mark.parametrize("points", [[[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [-1.0, 2.0], [1.0, 1.0]],
                                    [[0.0, 0.0], [5.0, 1.0], [2.0, 7.0]], [[1.0, 1.0], [4.0, 5.0]]])
def test_an_explicit_file_without_coordinates_gets_positions_that_fit_its_matrix(tmp_path, points):
    points = np.array(points)
    matrix = np.sqrt(((points[:, None] - points[None]) ** 2).sum(axis=-1))
    path = tmp_path / "planar.tsp"
    path.write_text("\n".join(["NAME: planar", "TYPE: TSP", f"DIMENSION: {len(points)}",
                               "EDGE_WEIGHT_TYPE: EXPLICIT", "EDGE_WEIGHT_FORMAT: FULL_MATRIX", "EDGE_WEIGHT_SECTION",
                               *(" ".join(repr(v) for v in row) for row in matrix.tolist())]))
    problem = read_instance(path, robots=1)
    placed = np.vstack([problem.robots, problem.tasks])
    np.testing.assert_allclose(np.sqrt(((placed[:, None] - placed[None]) ** 2).sum(axis=-1)), matrix, atol=1e-9)


def test_the_literature_files_read_as_their_names_say():
    instances = literature_instances()
    assert len(instances) == 12 and len({i.name for i in instances}) == 12
    for instance in instances:
        cities, salesmen = instance.name.removeprefix("mtsp").split("-m")
        problem = literature_problem(instance.name)
        assert problem.name == instance.name and instance.salesmen == int(salesmen)
        assert (problem.n_robots, problem.n_tasks) == (int(salesmen), int(cities) - 1)
        rows = [line.split() for line in instance.path.read_text().splitlines()[1:] if line.strip()]
        depot = [float(rows[0][1]), float(rows[0][2])]
        np.testing.assert_array_equal(problem.robots, [depot] * int(salesmen))
        assert problem.max_tasks.tolist() == [problem.n_tasks] * problem.n_robots
        assert np.isinf(problem.max_distance).all()
        a, b = [float(v) for v in rows[7][1:]], [float(v) for v in rows[30][1:]]
        assert problem.C_t[6, 29] == pytest.approx(math.dist(a, b), rel=1e-15)
        assert problem.C_rt[-1, 6] == pytest.approx(math.dist(depot, a), rel=1e-15)
        assert problem.C_tr[29, 0] == pytest.approx(math.dist(b, depot), rel=1e-15)


@pytest.mark.parametrize("name, bound", [("mtsp150-m3", 8457.47), ("mtsp100-m3", 6358.49)])
def test_known_lower_bounds_of_the_converted_instances(name, bound):
    # the matching bound's values measured on these instances before the conversion was written
    bounds = lower_bounds(literature_problem(name))
    assert bounds.matching_m == pytest.approx(bound, abs=0.005) and bounds.best_m >= bounds.matching_m


def test_no_best_published_value_is_below_the_lower_bound():
    for instance in literature_instances():
        assert lower_bound_m(literature_problem(instance.name)) <= instance.best_published + 0.005, instance.name


def test_a_solution_is_scored_with_real_euclidean_lengths():
    problem = literature_problem("mtsp51-m3")
    rows = [[float(v) for v in line.split()[1:]]
            for line in literature_instance("mtsp51-m3").path.read_text().splitlines()[1:]]
    routes = [list(range(0, 20)), list(range(20, 35)), list(range(35, 50))]
    expected = []
    for route in routes:
        stops = [rows[0]] + [rows[task + 1] for task in route] + [rows[0]]
        expected.append(sum(math.dist(a, b) for a, b in zip(stops, stops[1:])))
    np.testing.assert_allclose(evaluate(problem, Solution(routes)).distances_m, expected, rtol=1e-12)


def test_the_shipped_files_are_the_published_ones(shared_dir):
    source = shared_dir / "data" / "mtsp-literature"
    for instance in literature_instances():
        assert instance.path.read_bytes() == (source / instance.path.name).read_bytes()
    assert BEST_PUBLISHED.read_text() == (source / "best-published.csv").read_text()
    assert sorted(p.name for p in LITERATURE_DIR.glob("*.txt")) == sorted(p.name for p in source.glob("*.txt"))


def test_best_published_by_name():
    rows = [line.split(",") for line in BEST_PUBLISHED.read_text().splitlines()[1:]]
    for file, instance, salesmen, value in rows:
        assert best_published(f"{instance}-m{salesmen}") == float(value)
        assert literature_instance(f"{instance}-m{salesmen}").path.name == file
    with pytest.raises(InputError, match=r"'mtsp52-m3' is not a shipped literature instance \(known: mtsp51-m3"):
        best_published("mtsp52-m3")


def test_depot_options(formats_dir):
    path = formats_dir / "euc5.tsp"
    points = coordinates(path)
    one = read_instance(path, robots=3, depots=4)
    np.testing.assert_array_equal(one.robots, [points[4]] * 3)
    np.testing.assert_array_equal(one.tasks, [points[1], points[2], points[3], points[5]])
    np.testing.assert_array_equal(one.C_rt[0], [euc_2d(points[4], points[k]) for k in (1, 2, 3, 5)])
    each = read_instance(path, depots=[2, 5, 5])
    assert each.name == "euc5-m3" and each.n_tasks == 3
    np.testing.assert_array_equal(each.robots, [points[2], points[5], points[5]])
    np.testing.assert_array_equal(each.C_tr[:, 0], [euc_2d(points[k], points[2]) for k in (1, 3, 4)])
    assert read_instance(path, robots=2, depots=[1, 3]).n_robots == 2
    limited = read_instance(path, robots=2, max_tasks=[1, 3], max_distance=40.0)
    assert limited.max_tasks.tolist() == [1, 3] and limited.max_distance.tolist() == [40.0, 40.0]
    mtsp = read_instance(literature_instance("mtsp51-m3").path, robots=7)
    assert mtsp.name == "mtsp51-m7" and mtsp.n_robots == 7


@pytest.mark.parametrize("options, message", [
    ({}, r"robots: the file does not say how many robots; give their number"),
    ({"robots": 0}, r"robots: expected a positive integer, got 0"),
    ({"robots": 2, "depots": [1, 2, 3]}, r"depots: 3 depots for 2 robots"),
    ({"robots": 1, "depots": 6}, r"depots: 6 is not a node id \(the nodes are 1 to 5\)"),
    ({"depots": [1, 0]}, r"depots: 0 is not a node id"),
    ({"depots": [1, 2, 3, 4, 5]}, r"no node is left for a task"),
])
def test_bad_options_name_the_file(formats_dir, options, message):
    path = formats_dir / "euc5.tsp"
    with pytest.raises(InputError, match=message) as caught:
        read_instance(path, **options)
    assert str(caught.value).startswith(f"{path}: ")


EUC = ["NAME: bad", "TYPE: TSP", "DIMENSION: 3", "EDGE_WEIGHT_TYPE: EUC_2D", "NODE_COORD_SECTION",
       "1 0 0", "2 3 4", "3 6 8", "EOF"]


@pytest.mark.parametrize("lines, message", [
    (EUC[:4], r"bad.tsp: missing NODE_COORD_SECTION, which EDGE_WEIGHT_TYPE EUC_2D needs"),
    ([*EUC[:2], "DIMENSION: 4", *EUC[3:]], r"bad.tsp:5: NODE_COORD_SECTION lists 3 nodes, but DIMENSION is 4"),
    ([*EUC[:3], "EDGE_WEIGHT_TYPE: XRAY1", *EUC[4:]],
     r"bad.tsp:4: EDGE_WEIGHT_TYPE: unknown or unsupported type 'XRAY1' \(supported: EUC_2D, CEIL_2D, ATT, GEO, "),
    (EUC[:3] + EUC[4:], r"bad.tsp: missing EDGE_WEIGHT_TYPE"),
    (EUC[:2] + EUC[3:], r"bad.tsp: missing DIMENSION"),
    ([*EUC[:2], "DIMENSION: three", *EUC[3:]], r"bad.tsp:3: DIMENSION: expected a positive integer, got 'three'"),
    (["NAME: bad", "TYPE: CVRP", *EUC[2:]], r"bad.tsp:2: TYPE: 'CVRP' is not read here \(only TSP and ATSP\)"),
    ([*EUC[:6], "2 3", *EUC[7:]], r"bad.tsp:7: NODE_COORD_SECTION: expected 'id x y' \(two coordinates\), got 2"),
    ([*EUC[:6], "2 3 four", *EUC[7:]], r"bad.tsp:7: 'four' is not a number"),
    ([*EUC[:6], "9 3 4", *EUC[7:]], r"bad.tsp:7: NODE_COORD_SECTION: node id 9 is not one of 1 to 3"),
    ([*EUC[:6], "1 3 4", *EUC[7:]], r"bad.tsp:7: NODE_COORD_SECTION: node 1 is listed a second time"),
    ([*EUC[:4], "SHAPE: round", *EUC[4:]], r"bad.tsp:5: 'SHAPE' is not a TSPLIB keyword"),
    ([*EUC[:4], "DIMENSION: 3", *EUC[4:]], r"bad.tsp:5: DIMENSION appears a second time"),
    (["NAME: bad", "TYPE: TSP", "DIMENSION: 3", "EDGE_WEIGHT_TYPE: EXPLICIT", "EDGE_WEIGHT_SECTION", "1 2 3"],
     r"bad.tsp: missing EDGE_WEIGHT_FORMAT, which EDGE_WEIGHT_TYPE EXPLICIT needs"),
    (["NAME: bad", "TYPE: TSP", "DIMENSION: 3", "EDGE_WEIGHT_TYPE: EXPLICIT", "EDGE_WEIGHT_FORMAT: UPPER_ROW"],
     r"bad.tsp: missing EDGE_WEIGHT_SECTION, which EDGE_WEIGHT_TYPE EXPLICIT needs"),
    (["NAME: bad", "TYPE: TSP", "DIMENSION: 3", "EDGE_WEIGHT_TYPE: EXPLICIT", "EDGE_WEIGHT_FORMAT: UPPER_ROW",
      "EDGE_WEIGHT_SECTION", "1 2"],
     r"bad.tsp:6: EDGE_WEIGHT_SECTION: layout UPPER_ROW of DIMENSION 3 holds 3 numbers, got 2"),
    (["NAME: bad", "TYPE: TSP", "DIMENSION: 3", "EDGE_WEIGHT_TYPE: EXPLICIT", "EDGE_WEIGHT_FORMAT: UPPER_ROW",
      "EDGE_WEIGHT_SECTION", "1 -2 3"], r"bad.tsp:6: EDGE_WEIGHT_SECTION: the distance from node 1 to node 3 is "
                                        r"negative \(-2\)"),
    (["NAME: bad", "TYPE: TSP", "DIMENSION: 3", "EDGE_WEIGHT_TYPE: EXPLICIT", "EDGE_WEIGHT_FORMAT: UPPER_ROW",
      "EDGE_WEIGHT_SECTION", "1 2", "nan"], r"bad.tsp:8: 'nan' is not a finite number"),
    (["NAME: bad", "TYPE: TSP", "DIMENSION: 3", "EDGE_WEIGHT_TYPE: EXPLICIT", "EDGE_WEIGHT_FORMAT: UPPER_ROW",
      "EDGE_WEIGHT_SECTION", "1 2", "x"], r"bad.tsp:8: 'x' is not a number"),
    (["NAME: bad", "TYPE: TSP", "DIMENSION: 3", "EDGE_WEIGHT_TYPE: EXPLICIT", "EDGE_WEIGHT_FORMAT: UPPER_ROW",
      "EDGE_WEIGHT_SECTION", "1 2 3,5"], r"bad.tsp:7: '3,5' is not a number"),
    (["NAME: bad", "TYPE: TSP", "DIMENSION: 3", "EDGE_WEIGHT_TYPE: EXPLICIT", "EDGE_WEIGHT_FORMAT: DIAGONAL"],
     r"bad.tsp:5: EDGE_WEIGHT_FORMAT: unknown layout 'DIAGONAL'"),
])
def test_bad_tsplib_files_give_one_line_naming_file_and_line(tmp_path, lines, message):
    path = tmp_path / "bad.tsp"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=message) as caught:
        read_instance(path, robots=1)
    assert str(caught.value).startswith(str(path)) and "\n" not in str(caught.value)


@pytest.mark.parametrize("text, message", [
    ("mtsp3 EUC_2D 0\n1 0 0\n2 1 1\n", r"bad.txt:1: the number of salesmen must be positive, got 0"),
    ("mtsp3 EUC_2D 2\n1 0 0\n2 1\n", r"bad.txt:3: expected 'id x y', got 2 values"),
    ("mtsp3 EUC_2D 2\n1 0 0\n3 1 1\n", r"bad.txt:3: city id 3 where 2 was expected"),
    ("mtsp3 EUC_2D 2\n1 0 0\n2 1 y\n", r"bad.txt:3: expected 'id x y' \(an integer id, two numbers\), got '2 1 y'"),
    ("mtsp3 EUC_2D 2\n1 0 0\n", r"bad.txt: 1 cities; a depot and at least one other are needed"),
    ("a few words\nof no format\n", r"bad.txt: unknown format: expected an mrtpp-problem/1 JSON file, an mTSP file"),
    ("", r"bad.txt: unknown format"),
])
def test_bad_mtsp_files(tmp_path, text, message):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(InputError, match=message) as caught:
        read_instance(path)
    assert str(caught.value).startswith(str(path)) and "\n" not in str(caught.value)


def test_unreadable_files(tmp_path):
    with pytest.raises(InputError, match=r"missing.tsp: cannot read"):
        read_instance(tmp_path / "missing.tsp", robots=1)
    binary = tmp_path / "binary.tsp"
    binary.write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(InputError, match=r"binary.tsp: not a text file"):
        read_instance(binary, robots=1)


def test_mtsp_rounding_on_request():
    path = literature_instance("mtsp51-m3").path
    real, rounded = read_instance(path), read_instance(path, real_distances=False)
    np.testing.assert_array_equal(rounded.C_t, np.floor(real.C_t + 0.5))
    assert (rounded.C_t != real.C_t).any()


def same_problem(a, b):
    return (a.name == b.name and a.discount == b.discount and a.distance_unit == b.distance_unit
            and all(np.array_equal(getattr(a, key), getattr(b, key))
                    for key in ("robots", "tasks", "C_rt", "C_t", "C_tr", "max_tasks", "max_distance")))


@pytest.mark.parametrize("source, options", [("euc5.tsp", {"robots": 2}), ("geo5.tsp", {"depots": [2, 3]}),
                                             ("full4.atsp", {"robots": 2, "max_tasks": 2, "max_distance": 30.0}),
                                             ("lowdiag5.tsp", {"robots": 1, "discount": 0.9,
                                                               "distance_unit": 10.0})])
def test_round_trip_through_the_json_writer(formats_dir, tmp_path, source, options):
    out = tmp_path / "problem.json"
    problem = convert(formats_dir / source, out, **options)
    assert json.loads(out.read_text())["format"] == PROBLEM_FORMAT
    assert same_problem(load_problem(out), problem)
    assert same_problem(read_instance(out), problem)
    assert instance_format(out) == PROBLEM_FORMAT


def test_round_trip_of_a_literature_instance(tmp_path):
    out = tmp_path / "mtsp100-m5.json"
    problem = convert(literature_instance("mtsp100-m5").path, out)
    assert same_problem(load_problem(out), problem) and problem.name == "mtsp100-m5"
    with pytest.raises(InputError, match=r"mtsp100-m5.json: robots, real_distances cannot be given: "
                                         r"mrtpp-problem/1 files take none of them"):
        read_instance(out, robots=3, real_distances=True)


def test_formats_are_told_apart_and_gzip_is_read(formats_dir, tmp_path):
    assert instance_format(formats_dir / "att5.tsp") == "tsplib"
    assert instance_format(literature_instance("mtsp51-m5").path) == "mtsp"
    packed = tmp_path / "euc5.tsp.gz"
    with gzip.open(packed, "wb") as stream:
        stream.write((formats_dir / "euc5.tsp").read_bytes())
    assert same_problem(read_instance(packed, robots=2), read_instance(formats_dir / "euc5.tsp", robots=2))
    shutil.copy(formats_dir / "euc5.tsp", tmp_path / "no-name.tsp")
    unnamed = tmp_path / "no-name.tsp"
    unnamed.write_text("\n".join(line for line in unnamed.read_text().splitlines() if not line.startswith("NAME")))
    assert read_instance(unnamed, robots=1).name == "no-name-m1"
