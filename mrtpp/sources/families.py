"""Instance families: seeded draws of robots, tasks and per-robot limits on a polygon map.

The paper's protocol (Section V-B, :func:`mrtpp.sources.scenario.draw_instance`) draws tasks uniformly in the
free task area and many robots in a depot strip at the map's edge, with the same ``L_max`` and
``D_max`` for every robot; strong solvers all end close to the lower bound on it. The other families
change one thing each, to test what that protocol leaves untested:

- ``paper``: :func:`~mrtpp.sources.scenario.draw_instance` itself and the grid's limits unchanged, so an
  existing grid is this family.
- ``few-robots``: the paper's draw with the limits lifted: ``max_tasks`` raised to the number of tasks
  (never lowered) and no ``max_distance``, a min-max multiple TSP with given depots. Meant for few
  robots with long routes (``T500R10``, ``T1000R20``, infeasible under the paper's 15 tasks per robot);
  it tests route construction and balancing where no limit does the balancing.
- ``central-depot``: tasks as in the paper, every robot in one small yard around the free point nearest
  the task area's centre. All robots start together, so the split of the map between them is the
  solver's work alone (a single-depot min-max problem).
- ``depot-areas``: tasks as in the paper, robots dealt round-robin to four small yards around the free
  points nearest the centres of the task area's quadrants (multi-depot): which depot serves which part
  of the map is part of the problem.
- ``clustered``: tasks in :data:`CLUSTERS` Gaussian clusters whose centres are uniform free points of
  the task area, with a spread of :data:`CLUSTER_SPREAD` of the task area's shorter side; points in
  an obstacle or outside the task area are redrawn. Robots in the depot area. It tests whether a
  solver keeps a cluster on one route and sends robots to distant clusters in balance.
- ``heterogeneous``: the paper's draw with limits per robot: ``max_tasks[i]`` a uniform integer in
  :data:`TASKS_RANGE` times the grid's ``max_tasks`` (15 gives 5 to 25) and ``max_distance[i]``
  uniform in :data:`DISTANCE_RANGE` times the grid's ``max_distance`` (15 km gives 8 to 20 km, whole
  metres; none stays none). Should the capacities fall short of the tasks, the smallest ones are
  raised one at a time (lowest robot first) until they cover them, never beyond the range's top. It
  tests solvers that assume equal robots. Only the task count is made feasible: the distance limit
  stays the paper's soft limit, reported by the evaluator.

What a family needs from the map: every map has a task area (its bounds when the file names none).
``paper``, ``few-robots``, ``clustered`` and ``heterogeneous`` draw robots in the map's depot area, so they
need one (the built-in ``large`` map has one, ``medium`` and ``small`` have none); ``central-depot`` and
``depot-areas`` place their yards inside the task area and run on any map. Yards are squares of side
:data:`YARD_SPACING` minimum separations times ``ceil(sqrt(n))`` for ``n`` robots, clipped to the task
area. Every family keeps the minimum separation of :func:`~mrtpp.sources.scenario.draw_instance` (twice the
robot radius) between any two tasks and between any two robots, and places every point outside the
collision polygons of :class:`~mrtpp.planning.collision.CollisionModel`.

Seeds: :func:`family_seed` derives a draw's seed from (map, family, spec, trial); the ``paper`` family's is
:func:`~mrtpp.sources.scenario.derive_seed`'s, every other family's differs. For one seed, ``few-robots`` and
``heterogeneous`` have exactly the paper's points, and ``central-depot`` and ``depot-areas`` the paper's
tasks (their robots are drawn after the tasks from the same generator), so passing the paper's seed gives
paired instances that differ only in what the family changes.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from mrtpp.core.errors import InputError, shown
from mrtpp.maps import PolygonMap
from mrtpp.planning.collision import CollisionModel
from mrtpp.sources.scenario import Instance, InstanceSpec, derive_seed, draw_instance, parse_spec

CLUSTERS = 6
"""Number of task clusters of the ``clustered`` family."""

CLUSTER_SPREAD = 0.05
"""Standard deviation of a ``clustered`` cluster, as a fraction of the task area's shorter side (200 m on
the large map's 6000 x 4000 m task area)."""

YARD_SPACING = 4.0
"""Side of a depot yard per ``ceil(sqrt(n))`` robots, in minimum separations: room for ``n`` robots."""

DEPOT_AREAS = 4
"""Number of depot yards of the ``depot-areas`` family, one per quadrant of the task area."""

TASKS_RANGE = (1.0 / 3.0, 5.0 / 3.0)
"""``heterogeneous``: range of ``max_tasks[i]`` as multiples of the grid's ``max_tasks`` (rounded)."""

DISTANCE_RANGE = (8.0 / 15.0, 20.0 / 15.0)
"""``heterogeneous``: range of ``max_distance[i]`` as multiples of the grid's ``max_distance``."""

MAX_DRAWS = 200
"""Rejection-sampling rounds before a draw gives up with an :class:`InputError` (as ``draw_instance``)."""

_LIMITS_STREAM = 1
"""Second word of the ``heterogeneous`` limits generator's seed, so the limits do not reuse the points' draws."""


@dataclass(frozen=True)
class FamilyDraw:
    """One drawn instance of a family and the per-robot limits it sets.

    Attributes
    ----------
    family : the family's name (one of :func:`family_names`).
    instance : robot depots and task points in metres.
    max_tasks : (R,) int64, each robot's task capacity ``L_max^i``.
    max_distance_m : (R,) float64, each robot's travel limit ``D_max^i`` in metres (``inf``: none).
    """

    family: str
    instance: Instance
    max_tasks: np.ndarray
    max_distance_m: np.ndarray


@dataclass(frozen=True)
class _Draw:
    """What a family's draw function is given: the map, its collision model and the grid's values."""

    pmap: PolygonMap
    family: str
    spec: InstanceSpec
    seed: int
    robot_radius_m: float
    separation_m: float
    model: CollisionModel
    max_tasks: int
    max_distance_m: float

    def limits(self, max_tasks: int, max_distance_m: float) -> tuple[np.ndarray, np.ndarray]:
        """The same limits for every robot."""
        n = self.spec.n_robots
        return np.full(n, max_tasks, dtype=np.int64), np.full(n, max_distance_m, dtype=np.float64)

    def named(self, instance: Instance) -> Instance:
        """``instance`` named ``<family>-<spec>``."""
        return dataclasses.replace(instance, name=f"{self.family}-{self.spec.name}")

    def paper(self) -> Instance:
        """The paper's draw (:func:`~mrtpp.sources.scenario.draw_instance`) for this seed."""
        return draw_instance(self.pmap, self.spec, self.seed, robot_radius_m=self.robot_radius_m)


def _inside(points: np.ndarray, area) -> np.ndarray:
    xmin, ymin, xmax, ymax = area
    return (points[:, 0] >= xmin) & (points[:, 0] <= xmax) & (points[:, 1] >= ymin) & (points[:, 1] <= ymax)


def _uniform_in(area) -> Callable[[np.random.Generator, int], np.ndarray]:
    """Proposals uniform in ``area``, drawn as :func:`~mrtpp.sources.scenario.draw_instance` draws them."""
    xmin, ymin, xmax, ymax = area

    def propose(rng: np.random.Generator, n: int) -> np.ndarray:
        return np.column_stack([rng.uniform(xmin, xmax, n), rng.uniform(ymin, ymax, n)])

    return propose


def _draw_separated(draw: _Draw, rng: np.random.Generator, propose, area, n: int, what: str,
                    placed: np.ndarray | None = None) -> np.ndarray:
    """Rejection sampling: proposals kept when free, in ``area`` and a separation from every kept point.

    ``placed`` are points drawn before that the new ones also keep away from. With uniform proposals and
    nothing placed, the points are those of :func:`~mrtpp.sources.scenario.draw_instance` for the same generator.
    """
    placed = np.zeros((0, 2)) if placed is None else placed
    chosen = np.empty((len(placed) + n, 2))
    chosen[:len(placed)] = placed
    count = len(placed)
    for _ in range(MAX_DRAWS):
        if count == len(chosen):
            break
        candidates = propose(rng, 2 * (len(chosen) - count) + 8)
        for point in candidates[draw.model.points_free(candidates) & _inside(candidates, area)]:
            if count == len(chosen):
                break
            if count == 0 or np.min(np.hypot(*(chosen[:count] - point).T)) >= draw.separation_m:
                chosen[count] = point
                count += 1
    if count < len(chosen):
        raise InputError(f"{draw.pmap.source}: family '{draw.family}': could not place {n} {what} "
                         f"{draw.separation_m:g} m apart in the free area")
    return chosen[len(placed):]


def _nearest_free_point(draw: _Draw, target: np.ndarray) -> np.ndarray:
    """The free point of the task area nearest ``target``, on a grid of one separation's step around it."""
    area = draw.pmap.task_area
    step = draw.separation_m
    reach = step
    extent = max(area[2] - area[0], area[3] - area[1])
    while True:
        offsets = np.arange(-reach, reach + 0.5 * step, step)
        gx, gy = np.meshgrid(target[0] + offsets, target[1] + offsets)
        candidates = np.column_stack([gx.ravel(), gy.ravel()])
        candidates = candidates[_inside(candidates, area) & draw.model.points_free(candidates)]
        if len(candidates):
            return candidates[np.argmin(np.hypot(*(candidates - target).T))]
        if reach > extent:
            raise InputError(f"{draw.pmap.source}: family '{draw.family}': the task area has no free point")
        reach *= 2.0


def _yard(draw: _Draw, centre: np.ndarray, n_robots: int) -> tuple[float, float, float, float]:
    """The square depot yard for ``n_robots`` around ``centre``, clipped to the task area."""
    half = 0.5 * YARD_SPACING * draw.separation_m * math.ceil(math.sqrt(n_robots))
    xmin, ymin, xmax, ymax = draw.pmap.task_area
    return (max(xmin, centre[0] - half), max(ymin, centre[1] - half),
            min(xmax, centre[0] + half), min(ymax, centre[1] + half))


def _paper(draw: _Draw) -> tuple[Instance, np.ndarray, np.ndarray]:
    return draw.paper(), *draw.limits(draw.max_tasks, draw.max_distance_m)


def _few_robots(draw: _Draw) -> tuple[Instance, np.ndarray, np.ndarray]:
    return draw.named(draw.paper()), *draw.limits(max(draw.max_tasks, draw.spec.n_tasks), math.inf)


def _uniform_tasks(draw: _Draw, rng: np.random.Generator) -> np.ndarray:
    area = draw.pmap.task_area
    return _draw_separated(draw, rng, _uniform_in(area), area, draw.spec.n_tasks, "tasks")


def _central_depot(draw: _Draw) -> tuple[Instance, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(draw.seed)
    tasks = _uniform_tasks(draw, rng)
    xmin, ymin, xmax, ymax = draw.pmap.task_area
    centre = _nearest_free_point(draw, np.array([0.5 * (xmin + xmax), 0.5 * (ymin + ymax)]))
    yard = _yard(draw, centre, draw.spec.n_robots)
    robots = _draw_separated(draw, rng, _uniform_in(yard), yard, draw.spec.n_robots, "robots")
    instance = Instance(draw.spec.name, draw.pmap.name, robots, tasks, draw.seed)
    return draw.named(instance), *draw.limits(draw.max_tasks, draw.max_distance_m)


def _depot_areas(draw: _Draw) -> tuple[Instance, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(draw.seed)
    tasks = _uniform_tasks(draw, rng)
    xmin, ymin, xmax, ymax = draw.pmap.task_area
    n_robots = draw.spec.n_robots
    robots = np.empty((n_robots, 2))
    for area in range(min(DEPOT_AREAS, n_robots)):
        fx, fy = (0.25, 0.75)[area % 2], (0.25, 0.75)[area // 2]
        centre = _nearest_free_point(draw, np.array([xmin + fx * (xmax - xmin), ymin + fy * (ymax - ymin)]))
        members = np.arange(area, n_robots, DEPOT_AREAS)
        yard = _yard(draw, centre, len(members))
        placed = robots[np.arange(n_robots) % DEPOT_AREAS < area]
        robots[members] = _draw_separated(draw, rng, _uniform_in(yard), yard, len(members),
                                          f"robots in depot area {area}", placed)
    instance = Instance(draw.spec.name, draw.pmap.name, robots, tasks, draw.seed)
    return draw.named(instance), *draw.limits(draw.max_tasks, draw.max_distance_m)


def _clustered(draw: _Draw) -> tuple[Instance, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(draw.seed)
    area = draw.pmap.task_area
    centres = _draw_separated(dataclasses.replace(draw, separation_m=0.0), rng, _uniform_in(area), area,
                              CLUSTERS, "cluster centres")
    spread_m = CLUSTER_SPREAD * min(area[2] - area[0], area[3] - area[1])

    def propose(generator: np.random.Generator, n: int) -> np.ndarray:
        return centres[generator.integers(CLUSTERS, size=n)] + generator.normal(0.0, spread_m, (n, 2))

    tasks = _draw_separated(draw, rng, propose, area, draw.spec.n_tasks, "tasks")
    depots = draw.pmap.depot_area
    robots = _draw_separated(draw, rng, _uniform_in(depots), depots, draw.spec.n_robots, "robots")
    instance = Instance(draw.spec.name, draw.pmap.name, robots, tasks, draw.seed)
    return draw.named(instance), *draw.limits(draw.max_tasks, draw.max_distance_m)


def _heterogeneous(draw: _Draw) -> tuple[Instance, np.ndarray, np.ndarray]:
    n_robots, n_tasks = draw.spec.n_robots, draw.spec.n_tasks
    low = max(1, round(TASKS_RANGE[0] * draw.max_tasks))
    high = max(low, round(TASKS_RANGE[1] * draw.max_tasks))
    if high * n_robots < n_tasks:
        raise InputError(f"family 'heterogeneous' {draw.spec.name}: {n_robots} robots of at most {high} tasks "
                         f"each (max_tasks {draw.max_tasks}) cannot take {n_tasks} tasks")
    rng = np.random.default_rng([draw.seed, _LIMITS_STREAM])
    max_tasks = rng.integers(low, high + 1, size=n_robots).astype(np.int64)
    while max_tasks.sum() < n_tasks:
        max_tasks[np.argmin(max_tasks)] += 1
    if math.isinf(draw.max_distance_m):
        max_distance_m = np.full(n_robots, math.inf)
    else:
        low_m, high_m = (factor * draw.max_distance_m for factor in DISTANCE_RANGE)
        max_distance_m = np.round(rng.uniform(low_m, high_m, size=n_robots))
    return draw.named(draw.paper()), max_tasks, max_distance_m


_FAMILIES: dict[str, tuple[bool, Callable[[_Draw], tuple[Instance, np.ndarray, np.ndarray]]]] = {
    "paper": (True, _paper),
    "few-robots": (True, _few_robots),
    "central-depot": (False, _central_depot),
    "depot-areas": (False, _depot_areas),
    "clustered": (True, _clustered),
    "heterogeneous": (True, _heterogeneous),
}
"""Each family's name: whether it needs the map's depot area, and its draw."""
PAPER_FAMILY = "paper"
TASK_LIMIT_KEPT = ("paper", "central-depot", "depot-areas", "clustered")
"""The families whose robots all keep the grid's ``max_tasks`` (the others raise or vary it)."""


def family_names() -> list[str]:
    """The names of the families, in the order of the module docstring."""
    return list(_FAMILIES)


def _family(name: str) -> tuple[bool, Callable]:
    try:
        return _FAMILIES[name]
    except KeyError:
        raise InputError(f"instance family {shown(name)}: unknown (known: {', '.join(_FAMILIES)})") from None


def family_seed(map_name: str, family: str, spec: str, trial: int) -> int:
    """The seed of trial ``trial`` of ``spec`` in ``family`` on map ``map_name`` (63 bits, stable).

    ``paper`` gives :func:`~mrtpp.sources.scenario.derive_seed` ``(map_name, spec, trial)``, the seed every
    existing grid draws with; any other family hashes its name in with the spec, so its draws are others.
    """
    _family(family)
    return derive_seed(map_name, spec if family == "paper" else f"{family}:{spec}", trial)


def draw_family(pmap: PolygonMap, family: str, spec: InstanceSpec | str, seed: int, *, robot_radius_m: float = 2.5,
                max_tasks: int, max_distance_m: float | None) -> FamilyDraw:
    """Draw one instance of ``family`` on ``pmap`` from ``seed`` (see the module docstring).

    Parameters
    ----------
    pmap : the map; ``paper``, ``few-robots``, ``clustered`` and ``heterogeneous`` need its depot area.
    family : one of :func:`family_names`.
    spec : ``T<tasks>R<robots>``.
    seed : the generator's seed, usually :func:`family_seed`.
    robot_radius_m : the robot radius the collision model and the minimum separation use.
    max_tasks : the grid's task capacity per robot, which the family keeps, raises or varies.
    max_distance_m : the grid's travel limit per robot in metres (``None`` or ``inf``: none).

    Raises
    ------
    InputError
        An unknown family, bad limits, a map without the depot area the family needs, a map too
        crowded for the points, or ``heterogeneous`` capacities that cannot cover the tasks.
    """
    needs_depot_area, draw_function = _family(family)
    spec = parse_spec(spec) if isinstance(spec, str) else spec
    if needs_depot_area and pmap.depot_area is None:
        raise InputError(f"{pmap.source}: family '{family}' draws robots in the map's depot_area, and the map "
                         f"has none")
    if isinstance(max_tasks, bool) or not isinstance(max_tasks, (int, np.integer)) or max_tasks < 1:
        raise InputError(f"family '{family}': max_tasks: expected a positive integer, got {shown(max_tasks)}")
    limit_m = math.inf if max_distance_m is None else max_distance_m
    if isinstance(limit_m, bool) or not isinstance(limit_m, (int, float, np.number)) or not limit_m > 0:
        raise InputError(f"family '{family}': max_distance_m: expected a positive length or None, "
                         f"got {shown(max_distance_m)}")
    draw = _Draw(pmap, family, spec, seed, robot_radius_m, 2.0 * robot_radius_m,
                 CollisionModel.from_map(pmap, robot_radius_m), int(max_tasks), float(limit_m))
    instance, capacities, limits_m = draw_function(draw)
    return FamilyDraw(family, instance, capacities, limits_m)
