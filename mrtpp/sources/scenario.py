"""Instance specs (``T200R50``) and seeded instance drawing (the paper's Section V-B protocol).

An instance is a set of robot depots and task points on a map. Tasks are drawn uniformly in the free part
of the map's task area: each task lies outside every collision polygon (obstacles offset by the robot's
collision distance) and at least ``min_separation_m`` from every other task. Robots are drawn uniformly in
the depot area (the strip to the right of the large map, as in the paper's example instance).
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mrtpp.core.errors import InputError
from mrtpp.maps import PolygonMap
from mrtpp.planning.collision import CollisionModel

INSTANCE_FORMAT = "mrtpp-instance/1"
_SPEC = re.compile(r"^T(\d+)R(\d+)$")


@dataclass(frozen=True)
class InstanceSpec:
    """A parsed ``T<tasks>R<robots>`` spec."""

    n_tasks: int
    n_robots: int

    @property
    def name(self) -> str:
        return f"T{self.n_tasks}R{self.n_robots}"


@dataclass(frozen=True)
class Instance:
    """Robot depots and task points (metres) on a named map."""

    name: str
    map_name: str
    robots: np.ndarray
    tasks: np.ndarray
    seed: int | None = None

    @property
    def points(self) -> np.ndarray:
        """Robots first, then tasks: the point order used by the cost matrices."""
        return np.vstack([self.robots, self.tasks])


def parse_spec(text: str) -> InstanceSpec:
    """Parse ``T200R50`` into 200 tasks and 50 robots; anything else is an :class:`InputError`."""
    match = _SPEC.match(text.strip())
    if not match:
        raise InputError(f"instance spec '{text}': expected T<tasks>R<robots>, e.g. T200R50")
    n_tasks, n_robots = int(match[1]), int(match[2])
    if n_tasks < 1 or n_robots < 1:
        raise InputError(f"instance spec '{text}': needs at least one task and one robot")
    return InstanceSpec(n_tasks, n_robots)


def spec_size(text: str) -> tuple[int, int]:
    """(tasks, robots) of a ``T<tasks>R<robots>`` spec, for ordering instances by size."""
    spec = parse_spec(text)
    return spec.n_tasks, spec.n_robots


def is_spec(text: str) -> bool:
    """Whether ``text`` is a ``T<tasks>R<robots>`` spec (a grid's problem files have other names)."""
    try:
        parse_spec(text)
    except InputError:
        return False
    return True


def derive_seed(map_name: str, spec: str, trial: int) -> int:
    """A stable 63-bit seed from (map, spec, trial), so every machine draws the same instance."""
    digest = hashlib.sha256(f"{map_name}|{spec}|{trial}".encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1


def _uniform(rng: np.random.Generator, area, n: int) -> np.ndarray:
    xmin, ymin, xmax, ymax = area
    return np.column_stack([rng.uniform(xmin, xmax, n), rng.uniform(ymin, ymax, n)])


def draw_instance(
    pmap: PolygonMap,
    spec: InstanceSpec | str,
    seed: int,
    *,
    robot_radius_m: float = 2.5,
    min_separation_m: float | None = None,
    max_draws: int = 200,
) -> Instance:
    """Draw tasks and depots for ``spec`` on ``pmap`` from ``seed`` (Section V-B).

    Parameters
    ----------
    min_separation_m
        Smallest distance between two tasks and between two depots; default twice the robot radius.
    max_draws
        Rejection-sampling rounds before giving up with an :class:`InputError` (map too crowded).
    """
    spec = parse_spec(spec) if isinstance(spec, str) else spec
    if pmap.depot_area is None:
        raise InputError(f"{pmap.source}: map has no depot_area, cannot place robots")
    separation = 2.0 * robot_radius_m if min_separation_m is None else min_separation_m
    model = CollisionModel.from_map(pmap, robot_radius_m)
    rng = np.random.default_rng(seed)
    tasks = _draw_free(rng, model, pmap.task_area, spec.n_tasks, separation, max_draws, pmap, "tasks")
    robots = _draw_free(rng, model, pmap.depot_area, spec.n_robots, separation, max_draws, pmap, "robots")
    return Instance(spec.name, pmap.name, robots, tasks, seed)


def _draw_free(rng, model, area, n, separation, max_draws, pmap, what) -> np.ndarray:
    """Rejection sampling: uniform points, kept when free and ``separation`` from every kept point."""
    chosen = np.empty((n, 2))
    count = 0
    for _ in range(max_draws):
        if count == n:
            break
        candidates = _uniform(rng, area, 2 * (n - count) + 8)
        for point in candidates[model.points_free(candidates)]:
            if count == n:
                break
            if count == 0 or np.min(np.hypot(*(chosen[:count] - point).T)) >= separation:
                chosen[count] = point
                count += 1
    if count < n:
        raise InputError(f"{pmap.source}: could not place {n} {what} {separation:g} m apart in the free area")
    return chosen


def load_instance(path: str | Path) -> Instance:
    """Read an ``mrtpp-instance/1`` file (the paper's example instance uses this format)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise InputError(f"{path}: cannot read instance ({err})") from None
    if not isinstance(data, dict) or data.get("format") != INSTANCE_FORMAT:
        raise InputError(f"{path}: not an {INSTANCE_FORMAT} file")
    arrays = {}
    for key in ("robots", "tasks"):
        try:
            arr = np.asarray(data[key], dtype=np.float64)
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{path}: '{key}' must be a list of [x, y] points") from None
        if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) == 0 or not np.isfinite(arr).all():
            raise InputError(f"{path}: '{key}' must be a non-empty list of finite [x, y] points")
        arrays[key] = arr
    return Instance(str(data.get("name", path.stem)), str(data.get("map", "")), arrays["robots"],
                    arrays["tasks"], data.get("seed"))
