"""Polygon maps: the ``mrtpp-map/1`` format, validation, the built-in maps and their generator.

The workspace of the paper (Section II and Section V) is a rectangle with simple polygonal obstacles; the
Table-I instances (Section V-B) draw tasks in a task area and robot depots in a depot strip, and the path
experiment of Fig. 3 (Section V-A) uses a small (32 x 32 m), a medium (256 x 256 m) and a large
(6000 x 4000 m) map. The built-in maps ``large``, ``medium`` and ``small`` are the project's own, made by
:func:`generate_map` with the seeds in :data:`BUILTIN_SEEDS` and stored in ``scenarios/maps/``; the
paper's maps load from their files like any other map.

:func:`rasterise` turns a map into an occupancy grid for the grid planners (A*, JPS).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from mrtpp.errors import InputError
from mrtpp.geometry import offset_polygon

FORMAT = "mrtpp-map/1"
MAPS_DIR = Path(__file__).resolve().parents[2] / "scenarios" / "maps"

BUILTIN_SEEDS: dict[str, int] = {"large": 7, "medium": 2, "small": 2}
"""Generator seed of each built-in map: ``generate_map(name, BUILTIN_SEEDS[name])`` rebuilds its file."""

ROBOT_RADIUS_M: dict[str, float] = {"large": 2.5, "medium": 0.5, "small": 0.25}
"""Robot radius each built-in map is made for (its free space is connected for it).

The released implementation uses ``r = 2.5 m`` on the large map (reference-behaviour section 1). The
paper names no radius for the Fig. 3 path experiment, only grid resolutions of 0.25, 0.5 and 5 m for
the small, medium and large maps; the small and medium radii here equal their resolution.
"""

_REQUIRED_KEYS = ("format", "name", "bounds", "obstacles")
_OPTIONAL_KEYS = ("task_area", "depot_area")
_MITRE_LIMIT = 100.0


@dataclass(frozen=True, eq=False)
class PolygonMap:
    """A rectangular workspace with simple polygonal obstacles (metres).

    Attributes
    ----------
    name : map name, e.g. ``"large"``.
    bounds : ``(xmin, ymin, xmax, ymax)`` of the workspace.
    obstacles : per obstacle a read-only (k, 2) float64 array of its vertices in the file's order and
        orientation, not closed (a repeated first vertex and repeated consecutive vertices are dropped).
    task_area : ``(xmin, ymin, xmax, ymax)`` where tasks are drawn; the bounds when the file has none.
    depot_area : ``(xmin, ymin, xmax, ymax)`` where robot depots are drawn, or ``None``.
    source : where the map came from, used in messages (a file path or ``"built-in large"``).

    Two maps are equal when everything but ``source`` is equal.
    """

    name: str
    bounds: tuple[float, float, float, float]
    obstacles: tuple[np.ndarray, ...]
    task_area: tuple[float, float, float, float]
    depot_area: tuple[float, float, float, float] | None
    source: str

    def _key(self) -> tuple:
        return (self.name, self.bounds, self.task_area, self.depot_area,
                tuple((o.shape, o.tobytes()) for o in self.obstacles))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PolygonMap):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())


# ----------------------------------------------------------------------------------------------------
# Loading, saving, validation


def builtin_map_names() -> list[str]:
    """Names of the built-in maps, as accepted by :func:`load_map`."""
    return list(BUILTIN_SEEDS)


def load_map(spec: str | os.PathLike) -> PolygonMap:
    """Load a built-in map by name (``large``, ``medium``, ``small``) or a ``mrtpp-map/1`` file.

    Parameters
    ----------
    spec : a built-in name or a path to a map file.

    Raises
    ------
    InputError
        When the file cannot be read or is not a valid map; the one-line message names the file and
        the offending item.
    """
    if isinstance(spec, str) and spec in BUILTIN_SEEDS:
        path, source = MAPS_DIR / f"{spec}.json", f"built-in {spec}"
    else:
        path = Path(spec)
        source = str(spec)
        if not path.exists():
            known = ", ".join(builtin_map_names())
            raise InputError(f"{source}: no such map file or built-in map (built-in: {known})")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{source}: not a UTF-8 text file") from None
    except OSError as err:
        raise InputError(f"{source}: cannot read ({err.strerror})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        where = f"{err.msg} at line {err.lineno} column {err.colno}"
        raise InputError(f"{source}: malformed JSON ({where})") from None
    return map_from_dict(data, source)


def map_from_dict(data: dict, source: str) -> PolygonMap:
    """Validate a decoded ``mrtpp-map/1`` document and build the map.

    Checks: the format tag, no unknown and no missing keys, finite numeric coordinates, rectangles with
    positive size, at least 3 distinct and not collinear vertices per obstacle, simple (not
    self-intersecting) obstacles, obstacles and areas inside the bounds, and no two obstacles whose
    interiors intersect (touching is allowed). Obstacles and vertices are numbered from 0 in messages.

    Parameters
    ----------
    data : the decoded JSON object.
    source : file name or description used at the start of every error message.

    Raises
    ------
    InputError
        One line, ``"<source>: <item> <problem>"``.
    """
    if not isinstance(data, dict):
        raise InputError(f"{source}: a map must be a JSON object, got {type(data).__name__}")
    if "format" not in data:
        raise InputError(f"{source}: missing key 'format' (expected '{FORMAT}')")
    if data["format"] != FORMAT:
        raise InputError(f"{source}: unknown format {data['format']!r} (expected '{FORMAT}')")
    unknown = sorted(set(data) - set(_REQUIRED_KEYS) - set(_OPTIONAL_KEYS))
    if unknown:
        raise InputError(f"{source}: unknown key {unknown[0]!r}")
    missing = [key for key in _REQUIRED_KEYS if key not in data]
    if missing:
        raise InputError(f"{source}: missing key {missing[0]!r}")
    name = data["name"]
    if not isinstance(name, str) or not name:
        raise InputError(f"{source}: name must be a non-empty string")

    bounds = _rectangle(data["bounds"], "bounds", source)
    task_area = _rectangle(data["task_area"], "task_area", source) if "task_area" in data else bounds
    depot_area = None
    if data.get("depot_area") is not None:
        depot_area = _rectangle(data["depot_area"], "depot_area", source)
    frame = box(*bounds)
    for label, area in (("task_area", task_area), ("depot_area", depot_area)):
        if area is not None and not frame.covers(box(*area)):
            raise InputError(f"{source}: {label} {list(area)} lies outside bounds {list(bounds)}")

    raw = data["obstacles"]
    if not isinstance(raw, list):
        raise InputError(f"{source}: obstacles must be a list of polygons")
    obstacles = tuple(_vertices(item, index, source) for index, item in enumerate(raw))
    _check_polygons(obstacles, frame, source)
    return PolygonMap(name, bounds, obstacles, task_area, depot_area, source)


def map_to_dict(pmap: PolygonMap) -> dict:
    """The ``mrtpp-map/1`` document of a map (``depot_area`` only when the map has one)."""
    data = {"format": FORMAT, "name": pmap.name, "bounds": list(pmap.bounds),
            "task_area": list(pmap.task_area)}
    if pmap.depot_area is not None:
        data["depot_area"] = list(pmap.depot_area)
    data["obstacles"] = [o.tolist() for o in pmap.obstacles]
    return data


def save_map(pmap: PolygonMap, path: str | os.PathLike) -> None:
    """Write a map as ``mrtpp-map/1`` JSON, one obstacle per line; :func:`load_map` reads it back equal."""
    data = map_to_dict(pmap)
    obstacles = data.pop("obstacles")
    head = ",\n ".join(f"{json.dumps(key)}: {json.dumps(value)}" for key, value in data.items())
    body = "".join(f"\n  {json.dumps(o)}," for o in obstacles).rstrip(",")
    text = "{" + head + ',\n "obstacles": [' + body + ("\n ]}\n" if obstacles else "]}\n")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _rectangle(value: object, label: str, source: str) -> tuple[float, float, float, float]:
    if not isinstance(value, list) or len(value) != 4 or not all(_is_number(v) for v in value):
        raise InputError(f"{source}: {label} must be 4 numbers [xmin, ymin, xmax, ymax]")
    xmin, ymin, xmax, ymax = (float(v) for v in value)
    if not all(math.isfinite(v) for v in (xmin, ymin, xmax, ymax)):
        raise InputError(f"{source}: {label} has a non-finite coordinate")
    if not (xmin < xmax and ymin < ymax):
        raise InputError(f"{source}: {label} must have xmin < xmax and ymin < ymax, got {list(value)}")
    return xmin, ymin, xmax, ymax


def _vertices(item: object, index: int, source: str) -> np.ndarray:
    """Checked (k, 2) vertex array of obstacle ``index`` without repeated consecutive vertices."""
    if not isinstance(item, list):
        raise InputError(f"{source}: obstacle {index} must be a list of [x, y] vertices")
    for k, vertex in enumerate(item):
        if not isinstance(vertex, list) or len(vertex) != 2 or not all(_is_number(v) for v in vertex):
            raise InputError(f"{source}: obstacle {index} vertex {k} is not a pair of numbers [x, y]")
    v = np.array(item, dtype=np.float64).reshape(-1, 2)
    bad = ~np.isfinite(v).all(axis=1)
    if bad.any():
        vertex = int(np.argmax(bad))
        raise InputError(f"{source}: obstacle {index} vertex {vertex} has a non-finite coordinate")
    keep = np.any(v != np.roll(v, -1, axis=0), axis=1)
    if keep.any():
        v = v[keep]
    if len(np.unique(v, axis=0)) < 3:
        raise InputError(f"{source}: obstacle {index} has fewer than 3 distinct vertices")
    v.flags.writeable = False
    return v


def _shapely_polygons(obstacles: tuple[np.ndarray, ...]) -> np.ndarray:
    """(O,) array of shapely polygons, built in one vectorised call."""
    counts = [len(o) for o in obstacles]
    owner = np.repeat(np.arange(len(counts)), counts)
    rings = shapely.linearrings(np.concatenate(obstacles), indices=owner)
    return shapely.polygons(rings)


def _check_polygons(obstacles: tuple[np.ndarray, ...], frame: Polygon, source: str) -> None:
    """Simple, inside the frame, interiors pairwise disjoint (vectorised shapely, STRtree for pairs)."""
    if not obstacles:
        return
    polys = _shapely_polygons(obstacles)
    invalid = ~shapely.is_valid(polys)
    if invalid.any():
        index = int(np.argmax(invalid))
        v = obstacles[index]
        if np.linalg.matrix_rank(v - v[0]) < 2:
            raise InputError(f"{source}: obstacle {index} has zero area (its vertices are collinear)")
        raise InputError(f"{source}: obstacle {index} is self-intersecting")
    outside = ~shapely.covered_by(polys, frame)
    if outside.any():
        index = int(np.argmax(outside))
        raise InputError(f"{source}: obstacle {index} lies outside bounds {list(frame.bounds)}")
    first, second = shapely.STRtree(polys).query(polys, predicate="intersects")
    keep = first < second
    first, second = first[keep], second[keep]
    overlap = shapely.relate_pattern(polys[first], polys[second], "T********")
    if overlap.any():
        pairs = sorted(zip(first[overlap].tolist(), second[overlap].tolist()))
        i, j = pairs[0]
        raise InputError(f"{source}: obstacles {i} and {j} overlap")


# ----------------------------------------------------------------------------------------------------
# Measures


def covered_fraction(pmap: PolygonMap) -> float:
    """Fraction of the task area covered by obstacles (the paper's "17% of the area" for the large map)."""
    area = box(*pmap.task_area)
    if not pmap.obstacles:
        return 0.0
    union = shapely.union_all(_shapely_polygons(pmap.obstacles))
    return float(union.intersection(area).area / area.area)


def free_area_fraction(pmap: PolygonMap) -> float:
    """Fraction of the task area not covered by obstacles: ``1 - covered_fraction``."""
    return 1.0 - covered_fraction(pmap)


def inflated_obstacles(pmap: PolygonMap, distance_m: float) -> list[Polygon]:
    """Every obstacle offset outward by ``distance_m`` with mitred corners (Section IV-A inflation).

    The vertices are :func:`mrtpp.geometry.offset_polygon`, i.e. exactly the planners' collision
    polygons; where that offset folds over itself (a notch narrower than twice the distance), the
    region is taken from shapely's mitred buffer instead, which resolves the fold.
    """
    out = []
    for vertices in pmap.obstacles:
        if distance_m == 0.0:
            out.append(Polygon(vertices))
            continue
        poly = Polygon(offset_polygon(vertices, distance_m))
        if not poly.is_valid:
            poly = Polygon(vertices).buffer(distance_m, join_style="mitre", mitre_limit=_MITRE_LIMIT)
        out.append(poly)
    return out


def free_space_pieces(pmap: PolygonMap, inflate_m: float) -> int:
    """Number of connected pieces of the free space: bounds minus the obstacles inflated by ``inflate_m``.

    A robot whose collision offset is ``inflate_m`` can reach every free point from every other one
    exactly when this is 1.
    """
    free = box(*pmap.bounds).difference(shapely.union_all(inflated_obstacles(pmap, inflate_m)))
    return len(getattr(free, "geoms", [free])) if not free.is_empty else 0


# ----------------------------------------------------------------------------------------------------
# Occupancy grid


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """A square-cell grid over a map's bounds for the grid planners.

    Attributes
    ----------
    blocked : (ny, nx) bool; ``blocked[row, col]`` covers
        ``[x0 + col * res, x0 + (col + 1) * res] x [y0 + row * res, y0 + (row + 1) * res]``.
    origin : ``(x0, y0)``, the lower-left corner of cell (0, 0) (the map's ``xmin, ymin``).
    resolution_m : cell side in metres.
    """

    blocked: np.ndarray
    origin: tuple[float, float]
    resolution_m: float

    def world_to_cell(self, points: np.ndarray) -> np.ndarray:
        """(..., 2) int64 ``(row, col)`` of the cells holding the points; see :meth:`inside`.

        A point on the upper edge of the grid belongs to the last row or column.
        """
        p = np.asarray(points, dtype=np.float64)
        ny, nx = self.blocked.shape
        col = np.floor((p[..., 0] - self.origin[0]) / self.resolution_m).astype(np.int64)
        row = np.floor((p[..., 1] - self.origin[1]) / self.resolution_m).astype(np.int64)
        col = np.where((col == nx) & (p[..., 0] == self.origin[0] + nx * self.resolution_m), nx - 1, col)
        row = np.where((row == ny) & (p[..., 1] == self.origin[1] + ny * self.resolution_m), ny - 1, row)
        return np.stack((row, col), axis=-1)

    def cell_to_world(self, cells: np.ndarray) -> np.ndarray:
        """(..., 2) float64 ``(x, y)`` centres of the ``(row, col)`` cells."""
        c = np.asarray(cells)
        x = self.origin[0] + (c[..., 1] + 0.5) * self.resolution_m
        y = self.origin[1] + (c[..., 0] + 0.5) * self.resolution_m
        return np.stack((x, y), axis=-1)

    def inside(self, cells: np.ndarray) -> np.ndarray:
        """(...,) bool: do the ``(row, col)`` cells exist (lie within the bounds)?"""
        c = np.asarray(cells)
        ny, nx = self.blocked.shape
        return (c[..., 0] >= 0) & (c[..., 0] < ny) & (c[..., 1] >= 0) & (c[..., 1] < nx)


def rasterise(pmap: PolygonMap, resolution_m: float, inflate_m: float) -> OccupancyGrid:
    """Occupancy grid of a map: a cell is blocked when it touches an obstacle inflated by ``inflate_m``.

    Cells are closed squares, so a cell that only shares an edge or a corner with an inflated obstacle
    is blocked too. The grid covers the bounds, ``ceil(width / resolution)`` columns by
    ``ceil(height / resolution)`` rows; there are no cells outside the bounds (the last row and
    column stick out when the size is not a multiple of the resolution).

    Parameters
    ----------
    pmap : the map.
    resolution_m : cell side in metres (the paper's Fig. 3 uses 0.25, 0.5 and 5 m).
    inflate_m : offset of the obstacles in metres, e.g. the collision offset ``r + 2e``.

    Complexity: one vectorised shapely test per cell of each inflated obstacle's bounding box.
    """
    if not resolution_m > 0.0:
        raise ValueError(f"resolution_m must be positive, got {resolution_m}")
    xmin, ymin, xmax, ymax = pmap.bounds
    nx = max(1, math.ceil((xmax - xmin) / resolution_m - 1e-9))
    ny = max(1, math.ceil((ymax - ymin) / resolution_m - 1e-9))
    blocked = np.zeros((ny, nx), dtype=bool)
    for poly in inflated_obstacles(pmap, inflate_m):
        bx0, by0, bx1, by1 = poly.bounds
        c0 = max(0, math.floor((bx0 - xmin) / resolution_m) - 1)
        c1 = min(nx - 1, math.floor((bx1 - xmin) / resolution_m) + 1)
        r0 = max(0, math.floor((by0 - ymin) / resolution_m) - 1)
        r1 = min(ny - 1, math.floor((by1 - ymin) / resolution_m) + 1)
        if c0 > c1 or r0 > r1:
            continue
        cols = np.arange(c0, c1 + 1)
        rows = np.arange(r0, r1 + 1)
        x_lo = xmin + cols * resolution_m
        y_lo = ymin + rows * resolution_m
        cells = shapely.box(x_lo[None, :], y_lo[:, None], x_lo[None, :] + resolution_m,
                            y_lo[:, None] + resolution_m)
        shapely.prepare(poly)
        blocked[r0:r1 + 1, c0:c1 + 1] |= shapely.intersects(poly, cells)
    return OccupancyGrid(blocked, (xmin, ymin), float(resolution_m))


# ----------------------------------------------------------------------------------------------------
# The project's seeded generator

_LARGE_BOUNDS = (0.0, 0.0, 6150.0, 4050.0)
_LARGE_TASK_AREA = (0.0, 0.0, 6000.0, 4000.0)
_LARGE_DEPOT_AREA = (6050.0, 125.0, 6100.0, 3875.0)
_LARGE_OBSTACLES = 50
_LARGE_CONCAVE = 9
_LARGE_COVERAGE = 0.17
_LARGE_GAP_M = 100.0
_LARGE_MARGIN_M = 40.0

_PLACE_TRIES = 4000


def generate_map(kind: str, seed: int | None = None) -> PolygonMap:
    """Generate a map of one of the built-in kinds with the project's seeded generator.

    ``generate_map(name)`` (the seed from :data:`BUILTIN_SEEDS`: large 7, medium 2, small 2) reproduces
    the built-in map files exactly.

    - ``large``: bounds 6150 x 4050 m, task area 6000 x 4000 m, depot strip at x = 6050..6100 m (the
      layout of the paper's Table-I map, Section V-B); 50 axis-aligned obstacles, 9 of them concave
      (L, T or U), covering 17% of the task area, at least 100 m apart and 40 m inside the task area.
    - ``medium``: 256 x 256 m, 40% covered by ten or more winding, branching, strongly concave
      obstacles with 45 and 90 degree turns and cut corners (like the paper's Fig. 3 medium map), at
      least 8 m apart and 4 m inside the bounds, vertices on a 0.5 m grid; the free space stays one
      piece with every obstacle inflated by 2 m (the map's robot of 0.5 m needs 0.7 m).
    - ``small``: 32 x 32 m indoor floor (like the paper's small map): 1 m walls on a 1 m grid splitting
      the floor into rooms, each wall with a 2 or 3 m doorway and stopping 2 m short of the bounds,
      joined walls as one polygon, plus a few free-standing pieces of furniture; 5 to 15% covered,
      every room reachable.

    Unlike the paper's medium and small maps, no obstacle of these two touches the bounds. OVS
    (Section IV-A) has waypoints only inside the bounds and does not know that the boundary blocks,
    so an obstacle touching it forms a pocket the greedy vertex search walks into and cannot leave:
    with obstacles reaching the bounds, about 4% of the Fig. 3 queries failed on either map.

    Parameters
    ----------
    kind : ``"large"``, ``"medium"`` or ``"small"``.
    seed : generator seed; ``None`` for the built-in map's seed.

    Raises
    ------
    InputError
        For an unknown kind.
    RuntimeError
        When the random placement fails for this seed (none of seeds 0-24 does for any kind).
    """
    if kind not in _GENERATORS:
        raise InputError(f"unknown map kind {kind!r} (known: {', '.join(_GENERATORS)})")
    seed = BUILTIN_SEEDS[kind] if seed is None else int(seed)
    rng = np.random.default_rng(seed)
    bounds, task_area, depot_area, polygons = _GENERATORS[kind](rng, seed)
    obstacles = []
    for vertices in polygons:
        v = np.asarray(vertices, dtype=np.float64)
        v.flags.writeable = False
        obstacles.append(v)
    return PolygonMap(kind, bounds, tuple(obstacles), task_area, depot_area, f"generated {kind} seed {seed}")


def _rectilinear_shape(kind: str, rng: np.random.Generator) -> np.ndarray:
    """Vertices of a rectangle or an L, T or U shape in local coordinates, before scaling (metres)."""
    if kind == "rect":
        area = math.exp(rng.uniform(math.log(1.5e4), math.log(2.2e5)))
        aspect = math.exp(rng.uniform(0.0, math.log(5.0)))
        w, h = math.sqrt(area * aspect), math.sqrt(area / aspect)
        v = np.array([[0, 0], [w, 0], [w, h], [0, h]], dtype=np.float64)
    else:
        area = math.exp(rng.uniform(math.log(8.0e4), math.log(3.5e5)))
        aspect = math.exp(rng.uniform(0.0, math.log(1.8)))
        w, h = math.sqrt(area * aspect), math.sqrt(area / aspect)
        if kind == "L":
            cw, ch = w * rng.uniform(0.35, 0.65), h * rng.uniform(0.35, 0.65)
            v = np.array([[0, 0], [w, 0], [w, h - ch], [w - cw, h - ch], [w - cw, h], [0, h]])
        elif kind == "T":
            t, sw = h * rng.uniform(0.3, 0.45), w * rng.uniform(0.25, 0.45)
            sx = (w - sw) * rng.uniform(0.3, 0.7)
            v = np.array([[sx, 0], [sx + sw, 0], [sx + sw, h - t], [w, h - t], [w, h], [0, h],
                          [0, h - t], [sx, h - t]])
        else:
            nw, nd = w * rng.uniform(0.3, 0.5), h * rng.uniform(0.4, 0.7)
            nx = (w - nw) * rng.uniform(0.35, 0.65)
            v = np.array([[0, 0], [w, 0], [w, h], [nx + nw, h], [nx + nw, h - nd], [nx, h - nd],
                          [nx, h], [0, h]])
    for _ in range(int(rng.integers(4))):
        v = np.column_stack((-v[:, 1], v[:, 0]))
    if rng.random() < 0.5:
        v = v * np.array([-1.0, 1.0])
    return v - v.min(axis=0)


def _generate_large(rng: np.random.Generator, seed: int):
    kinds = ["rect"] * (_LARGE_OBSTACLES - _LARGE_CONCAVE) + list(rng.choice(["L", "T", "U"], _LARGE_CONCAVE))
    shapes = [_rectilinear_shape(kind, rng) for kind in kinds]
    areas = np.array([Polygon(s).area for s in shapes])
    tx0, ty0, tx1, ty1 = _LARGE_TASK_AREA
    scale = math.sqrt(_LARGE_COVERAGE * (tx1 - tx0) * (ty1 - ty0) / areas.sum())
    placed: list[Polygon] = []
    for index in np.argsort(-areas, kind="stable"):
        shape = np.round(shapes[index] * scale * 2.0) / 2.0
        w, h = shape.max(axis=0)
        for _ in range(_PLACE_TRIES):
            x = rng.uniform(tx0 + _LARGE_MARGIN_M, tx1 - _LARGE_MARGIN_M - w)
            y = rng.uniform(ty0 + _LARGE_MARGIN_M, ty1 - _LARGE_MARGIN_M - h)
            candidate = Polygon(np.round(shape + [x, y], 2))
            if not placed or shapely.distance(np.array(placed), candidate).min() >= _LARGE_GAP_M:
                placed.append(candidate)
                break
        else:
            raise RuntimeError(f"generate_map('large', {seed}): could not place obstacle {len(placed)}")
    polygons = [np.asarray(p.exterior.coords)[:-1] for p in placed]
    return _LARGE_BOUNDS, _LARGE_TASK_AREA, _LARGE_DEPOT_AREA, polygons


_MEDIUM_BOUNDS = (0.0, 0.0, 256.0, 256.0)
_MEDIUM_COVERAGE = 0.40
_MEDIUM_SEEDS = 10
_MEDIUM_GAP_M = 8.0
_MEDIUM_THICKEN_M = 8.0
_MEDIUM_GRID_M = 0.5
_MEDIUM_CHECK_OFFSET_M = 2.0
_MEDIUM_SLOT_LOSS_M2 = 2.0
_MEDIUM_BRANCH_PROBABILITY = 0.25
_MEDIUM_GIVE_UP = 8
_MEDIUM_BOUNDARY_GAP_M = 4.0
_TURNS = np.array([-2, -1, 0, 1, 2])
_TURN_WEIGHTS = np.array([0.2, 0.25, 0.1, 0.25, 0.2])
_DIRECTIONS = np.array([[math.cos(k * math.pi / 4), math.sin(k * math.pi / 4)] for k in range(8)])


def _slot_loss_m2(free: Polygon, width_m: float) -> float:
    """Area of the free space in places narrower than ``width_m`` (a mitred opening)."""
    half = 0.5 * width_m
    opened = free.buffer(-half, join_style="mitre", mitre_limit=_MITRE_LIMIT).buffer(
        half, join_style="mitre", mitre_limit=_MITRE_LIMIT)
    return free.area - opened.intersection(free).area


def _thicken(shape: Polygon, distance_m: float) -> Polygon:
    """Offset by ``distance_m`` with corners cut at ``distance_m``: never more than that from ``shape``."""
    return shape.buffer(distance_m, join_style="mitre", mitre_limit=1.0)


class _Layout:
    """Obstacles on a frame and the checks a new or grown obstacle must pass.

    A shape fits when it keeps ``gap_m`` to every other obstacle, the free space stays one piece (also
    with every obstacle offset by ``check_offset_m``) and, with ``slots`` on, no new part of the free
    space is narrower than ``gap_m`` (between the shape and the frame, or the shape and itself).
    """

    def __init__(self, frame: Polygon, gap_m: float, check_offset_m: float, slots: bool) -> None:
        self.frame = frame
        self.gap_m = gap_m
        self.check_offset_m = check_offset_m
        self.slots = slots
        self.shapes: list[Polygon] = []
        self.slot_loss_m2 = 0.0

    def fits(self, shape: Polygon, index: int) -> float | None:
        """The free-space slot loss with ``shape`` as obstacle ``index`` (may be new), else ``None``."""
        if not isinstance(shape, Polygon) or shape.is_empty or shape.interiors:
            return None
        others = self.shapes[:index] + self.shapes[index + 1:]
        if others and shapely.distance(np.array(others), shape).min() < self.gap_m:
            return None
        free = self.frame.difference(shapely.union_all(others + [shape]))
        if not isinstance(free, Polygon):
            return None
        loss = _slot_loss_m2(free, self.gap_m) if self.slots else 0.0
        if loss - self.slot_loss_m2 > _MEDIUM_SLOT_LOSS_M2:
            return None
        inflated = shapely.union_all(shapely.buffer(np.array(others + [shape]), self.check_offset_m,
                                                    join_style="mitre", mitre_limit=_MITRE_LIMIT))
        if not isinstance(self.frame.difference(inflated), Polygon):
            return None
        return loss

    def put(self, shape: Polygon, index: int, loss: float) -> None:
        if index == len(self.shapes):
            self.shapes.append(shape)
        else:
            self.shapes[index] = shape
        self.slot_loss_m2 = loss

    def far_point(self, rng: np.random.Generator) -> np.ndarray:
        """The one of 32 random points farthest from every obstacle."""
        xmin, ymin, xmax, ymax = self.frame.bounds
        points = rng.uniform((xmin, ymin), (xmax, ymax), size=(32, 2))
        if not self.shapes:
            return points[0]
        distance = shapely.distance(shapely.points(points)[:, None], np.array(self.shapes)[None, :])
        return points[int(np.argmax(distance.min(axis=1)))]


class _Skeleton:
    """The branching polyline of one winding obstacle: arms of segments in the 8 compass directions."""

    def __init__(self, start: np.ndarray, half_width_m: float) -> None:
        self.half_width_m = half_width_m
        self.arms: list[list[np.ndarray]] = [[start]]
        self.headings: list[list[int]] = [[]]

    def _segments(self):
        for arm, headings in zip(self.arms, self.headings):
            yield from zip(arm[:-1], arm[1:], headings)

    def _proposal(self, rng: np.random.Generator, frame: Polygon) -> tuple[int | None, np.ndarray, list[int]]:
        """(arm to extend or ``None`` for a new branch, start point, directions to try in order).

        Mostly an arm whose end is inside the frame grows there, turning by 0, 45 or 90 degrees;
        sometimes a new arm branches off a random vertex. No two segments at a vertex make an angle
        below 90 degrees.
        """
        open_arms = [i for i, arm in enumerate(self.arms) if frame.contains(shapely.Point(arm[-1]))]
        n_segments = sum(len(h) for h in self.headings)
        arm_index = None
        if n_segments < 2 or (open_arms and rng.random() >= _MEDIUM_BRANCH_PROBABILITY):
            arm_index = open_arms[int(rng.integers(len(open_arms)))] if open_arms else 0
            start = self.arms[arm_index][-1]
            headings = self.headings[arm_index]
            base = headings[-1] if headings else int(rng.integers(8))
        else:
            arm = self.arms[int(rng.integers(len(self.arms)))]
            start = arm[int(rng.integers(len(arm)))]
        away = [h if a is start else (h + 4) % 8 for a, b, h in self._segments() if start is a or start is b]
        if arm_index is None:
            base = (away[0] + 2) % 8
        turns = rng.choice(_TURNS, size=len(_TURNS), replace=False, p=_TURN_WEIGHTS)
        directions = [(base + int(t)) % 8 for t in turns]
        wide = [d for d in directions if all(min((d - b) % 8, (b - d) % 8) >= 2 for b in away)]
        return arm_index, start, wide

    def _shape(self, frame: Polygon, arms: list[list[np.ndarray]]) -> Polygon:
        lines = shapely.MultiLineString([np.array(arm) for arm in arms if len(arm) > 1])
        body = lines.buffer(self.half_width_m, cap_style="square", join_style="mitre", mitre_limit=2.0)
        return shapely.set_precision(body.intersection(frame), _MEDIUM_GRID_M).simplify(0.0)

    def grow(self, rng: np.random.Generator, layout: _Layout, index: int) -> bool:
        """Add one segment 10 to 30 m long if one fits the layout as obstacle ``index``."""
        arm_index, start, directions = self._proposal(rng, layout.frame)
        length = rng.uniform(10.0, 30.0)
        for direction in directions:
            end = start + length * _DIRECTIONS[direction]
            arms = [list(arm) for arm in self.arms]
            headings = [list(h) for h in self.headings]
            if arm_index is None:
                arms.append([start, end])
                headings.append([direction])
            else:
                arms[arm_index].append(end)
                headings[arm_index].append(direction)
            shape = self._shape(layout.frame, arms)
            loss = layout.fits(shape, index)
            if loss is None:
                continue
            self.arms, self.headings = arms, headings
            layout.put(shape, index, loss)
            return True
        return False


def _generate_medium(rng: np.random.Generator, seed: int):
    """Branching winding skeletons grown side by side with room to spare, then thickened to 40%.

    Ten skeletons start at far-apart points and grow in turns, one segment at a time, until none can
    grow (a new one starts at the farthest point when coverage is short); each grown shape keeps the
    final gap plus twice the largest thickening to the others. All obstacles are then offset alike (cut
    corners, so gaps shrink by at most twice the offset) by the distance that gives the target
    coverage, snapped to the 0.5 m grid and checked once more with the final gap.
    Everything is laid out in a frame 4 m inside the bounds, so no obstacle touches them (see
    :func:`generate_map`).
    """
    xmin, ymin, xmax, ymax = _MEDIUM_BOUNDS
    gap = _MEDIUM_BOUNDARY_GAP_M
    frame = box(xmin + gap, ymin + gap, xmax - gap, ymax - gap)
    bounds_area = (xmax - xmin) * (ymax - ymin)
    target = _MEDIUM_COVERAGE * bounds_area
    layout = _Layout(frame, _MEDIUM_GAP_M + 2.0 * (_MEDIUM_THICKEN_M + _MEDIUM_GRID_M),
                     _MEDIUM_CHECK_OFFSET_M + _MEDIUM_THICKEN_M, slots=True)

    def coverage(distance_m: float) -> float:
        thick = shapely.buffer(np.array(layout.shapes), distance_m, join_style="mitre", mitre_limit=1.0)
        return shapely.union_all(thick).intersection(frame).area

    skeletons: list[_Skeleton] = []
    failures: list[int] = []
    for _ in range(_PLACE_TRIES):
        if layout.shapes and coverage(_MEDIUM_THICKEN_M) >= target + 0.02 * bounds_area:
            break
        active = [i for i, f in enumerate(failures) if f < _MEDIUM_GIVE_UP]
        if len(skeletons) < _MEDIUM_SEEDS or not active:
            skeletons.append(_Skeleton(layout.far_point(rng), 0.5 * round(2.0 * rng.uniform(1.5, 4.5))))
            failures.append(0)
            if not skeletons[-1].grow(rng, layout, len(layout.shapes)):
                skeletons.pop()
                failures.pop()
            continue
        for i in active:
            failures[i] = 0 if skeletons[i].grow(rng, layout, i) else failures[i] + 1
    else:
        raise RuntimeError(f"generate_map('medium', {seed}): could not place enough obstacles")
    low, high = 0.0, _MEDIUM_THICKEN_M
    for _ in range(30):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if coverage(mid) < target else (low, mid)
    final = _Layout(frame, _MEDIUM_GAP_M, _MEDIUM_CHECK_OFFSET_M, slots=False)
    for shape in layout.shapes:
        shape = shapely.set_precision(_thicken(shape, high).intersection(frame), _MEDIUM_GRID_M).simplify(0.0)
        loss = final.fits(shape, len(final.shapes))
        if loss is None:
            raise RuntimeError(f"generate_map('medium', {seed}): thickened obstacles do not fit")
        final.put(shape, len(final.shapes), loss)
    return _MEDIUM_BOUNDS, _MEDIUM_BOUNDS, None, [
        np.asarray(shapely.orient_polygons(p).exterior.coords)[:-1] for p in final.shapes]


_SMALL_BOUNDS = (0.0, 0.0, 32.0, 32.0)
_SMALL_WALL_M = 1
_SMALL_ROOM_MIN_M = 6
_SMALL_DOOR_M = (2, 3)
_SMALL_DOOR_MARGIN_M = 2
_SMALL_STOP_PROBABILITY = 0.3
_SMALL_FURNITURE_CLEARANCE_M = 2
_SMALL_BOUNDARY_GAP_M = 2


def _box_gap(a: tuple, b: tuple) -> float:
    """Distance between two axis-aligned boxes ``(x0, y0, x1, y1)``."""
    dx = max(a[0] - b[2], b[0] - a[2], 0.0)
    dy = max(a[1] - b[3], b[1] - a[3], 0.0)
    return math.hypot(dx, dy)


def _generate_small(rng: np.random.Generator, seed: int):
    """Rooms by recursive splitting with 1 m walls, one doorway per wall, then furniture in the rooms.

    Every split wall has a doorway (2 or 3 m) at least 2 m from its ends and no later wall ends within
    1 m of a doorway, so every room stays reachable. Walls then stop 2 m short of the bounds (see
    :func:`generate_map`; a doorway 2 m from such an end joins that gap), and touching walls are one
    polygon, a wall system. Pieces of furniture (1 to 3 m) stand at least 2 m from the walls, the
    bounds and each other.
    """
    walls: list[tuple[int, int, int, int]] = []
    doors: list[tuple[int, int, int, int]] = []
    rooms: list[tuple[int, int, int, int]] = []
    wall, room_min = _SMALL_WALL_M, _SMALL_ROOM_MIN_M

    def split(x0: int, y0: int, x1: int, y1: int, depth: int) -> None:
        options = []
        if x1 - x0 >= 2 * room_min + wall:
            options.append(0)
        if y1 - y0 >= 2 * room_min + wall:
            options.append(1)
        if not options or (depth >= 2 and rng.random() < _SMALL_STOP_PROBABILITY):
            rooms.append((x0, y0, x1, y1))
            return
        longer = 0 if x1 - x0 >= y1 - y0 else 1
        axis = options[0] if len(options) == 1 else (longer if rng.random() < 0.7 else 1 - longer)
        lo, hi = (x0, x1) if axis == 0 else (y0, y1)
        across = (y0, y1) if axis == 0 else (x0, x1)
        candidates = []
        for k in range(lo + room_min, hi - room_min - wall + 1):
            piece = (k, across[0], k + wall, across[1]) if axis == 0 else (across[0], k, across[1], k + wall)
            if all(_box_gap(piece, door) >= 1.0 for door in doors):
                candidates.append(piece)
        if not candidates:
            rooms.append((x0, y0, x1, y1))
            return
        piece = candidates[int(rng.integers(len(candidates)))]
        span = across[1] - across[0]
        width = int(rng.choice([w for w in _SMALL_DOOR_M if w + 2 * _SMALL_DOOR_MARGIN_M <= span]))
        d = int(rng.integers(across[0] + _SMALL_DOOR_MARGIN_M, across[1] - _SMALL_DOOR_MARGIN_M - width + 1))
        door = (piece[0], d, piece[2], d + width) if axis == 0 else (d, piece[1], d + width, piece[3])
        walls.append(piece)
        doors.append(door)
        if axis == 0:
            split(x0, y0, piece[0], y1, depth + 1)
            split(piece[2], y0, x1, y1, depth + 1)
        else:
            split(x0, y0, x1, piece[1], depth + 1)
            split(x0, piece[3], x1, y1, depth + 1)

    xmin, ymin, xmax, ymax = (int(v) for v in _SMALL_BOUNDS)
    split(xmin, ymin, xmax, ymax, 0)
    furniture: list[tuple[int, int, int, int]] = []
    clearance = _SMALL_FURNITURE_CLEARANCE_M
    for x0, y0, x1, y1 in rooms:
        for _ in range(int(rng.integers(0, 3))):
            w, h = (int(v) for v in rng.integers(1, 4, size=2))
            if x1 - x0 - 2 * clearance < w or y1 - y0 - 2 * clearance < h:
                continue
            fx = int(rng.integers(x0 + clearance, x1 - clearance - w + 1))
            fy = int(rng.integers(y0 + clearance, y1 - clearance - h + 1))
            item = (fx, fy, fx + w, fy + h)
            if all(_box_gap(item, other) >= clearance for other in furniture):
                furniture.append(item)
    gap = _SMALL_BOUNDARY_GAP_M
    walls = [(x0 + gap * (x0 == xmin), y0 + gap * (y0 == ymin),
              x1 - gap * (x1 == xmax), y1 - gap * (y1 == ymax)) for x0, y0, x1, y1 in walls]
    solid = shapely.union_all([box(*w) for w in walls]).difference(
        shapely.union_all([box(*d) for d in doors]))
    pieces = list(getattr(solid, "geoms", [solid])) + [box(*f) for f in furniture]
    polygons = [np.asarray(shapely.orient_polygons(p.simplify(0.0)).exterior.coords)[:-1] for p in pieces]
    return _SMALL_BOUNDS, _SMALL_BOUNDS, None, polygons


_GENERATORS = {"large": _generate_large, "medium": _generate_medium, "small": _generate_small}
