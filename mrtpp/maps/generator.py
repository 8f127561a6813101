"""The project's seeded generator of the built-in maps ``large``, ``medium`` and ``small``.

The maps are in the spirit of the paper's (Section V): the Table-I map's layout (Section V-B) and the
Fig. 3 medium and small maps (Section V-A); :func:`generate_map` with the seeds in
:data:`mrtpp.maps.model.BUILTIN_SEEDS` rebuilds the files in ``mrtpp/scenarios/maps/`` byte for byte.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from mrtpp.core.errors import InputError
from mrtpp.maps.freespace import MITRE_LIMIT
from mrtpp.maps.model import BUILTIN_SEEDS, PolygonMap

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
    opened = free.buffer(-half, join_style="mitre", mitre_limit=MITRE_LIMIT).buffer(
        half, join_style="mitre", mitre_limit=MITRE_LIMIT)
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
                                                    join_style="mitre", mitre_limit=MITRE_LIMIT))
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
