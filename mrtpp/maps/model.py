"""Polygon maps: the map model, the ``mrtpp-map/1`` file format and its validation.

The workspace of the paper (Section II and Section V) is a rectangle with simple polygonal obstacles; the
Table-I instances (Section V-B) draw tasks in a task area and robot depots in a depot strip, and the path
experiment of Fig. 3 (Section V-A) uses a small (32 x 32 m), a medium (256 x 256 m) and a large
(6000 x 4000 m) map. The built-in maps ``large``, ``medium`` and ``small`` are the project's own, made by
:func:`mrtpp.maps.generator.generate_map` with the seeds in :data:`BUILTIN_SEEDS` and stored in
``mrtpp/scenarios/maps/``; the paper's maps load from their files like any other map.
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

from mrtpp.core.data import SCENARIO_DIR
from mrtpp.core.errors import InputError, shown

FORMAT = "mrtpp-map/1"
MAPS_DIR = SCENARIO_DIR / "maps"

BUILTIN_SEEDS: dict[str, int] = {"large": 7, "medium": 2, "small": 2}
"""Generator seed of each built-in map: ``generate_map(name, BUILTIN_SEEDS[name])`` rebuilds its file."""

ROBOT_RADIUS_M: dict[str, float] = {"large": 2.5, "medium": 0.5, "small": 0.25}
"""Robot radius each built-in map is made for (its free space is connected for it).

The released implementation uses ``r = 2.5 m`` on the large map. The
paper names no radius for the Fig. 3 path experiment, only grid resolutions of 0.25, 0.5 and 5 m for
the small, medium and large maps; the small and medium radii here equal their resolution.
"""

_REQUIRED_KEYS = ("format", "name", "bounds", "obstacles")
_OPTIONAL_KEYS = ("task_area", "depot_area")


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
    except RecursionError:
        raise InputError(f"{source}: malformed JSON (nested too deeply to decode)") from None
    except ValueError as err:  # an integer of more digits than Python converts
        raise InputError(f"{source}: malformed JSON ({err})") from None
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
        raise InputError(f"{source}: unknown format {shown(data['format'])} (expected '{FORMAT}')")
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


def _is_finite(value: int | float) -> bool:
    """Is the number a finite float64? An integer beyond the float range is not."""
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def _rectangle(value: object, label: str, source: str) -> tuple[float, float, float, float]:
    if not isinstance(value, list) or len(value) != 4 or not all(_is_number(v) for v in value):
        raise InputError(f"{source}: {label} must be 4 numbers [xmin, ymin, xmax, ymax]")
    if not all(_is_finite(v) for v in value):
        raise InputError(f"{source}: {label} has a non-finite coordinate")
    xmin, ymin, xmax, ymax = (float(v) for v in value)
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
    try:
        v = np.array(item, dtype=np.float64).reshape(-1, 2)
    except OverflowError:  # an integer beyond the float range, as infinite as a float
        v = np.array([[c if _is_finite(c) else math.inf for c in vertex] for vertex in item]).reshape(-1, 2)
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


def shapely_polygons(obstacles: tuple[np.ndarray, ...]) -> np.ndarray:
    """(O,) array of shapely polygons, built in one vectorised call."""
    counts = [len(o) for o in obstacles]
    owner = np.repeat(np.arange(len(counts)), counts)
    rings = shapely.linearrings(np.concatenate(obstacles), indices=owner)
    return shapely.polygons(rings)


def _check_polygons(obstacles: tuple[np.ndarray, ...], frame: Polygon, source: str) -> None:
    """Simple, inside the frame, interiors pairwise disjoint (vectorised shapely, STRtree for pairs)."""
    if not obstacles:
        return
    polys = shapely_polygons(obstacles)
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


