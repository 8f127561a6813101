"""The ``instances`` source: seeded random draws of an instance family on the grid's map, one per trial.

A group's ``instances = ["T200R50", ...]`` are ``T<tasks>R<robots>`` specs; ``family`` (default ``paper``,
the paper's Section V-B protocol) names the family of :mod:`mrtpp.sources.families` they are drawn from.
Trial ``k`` of a spec is drawn from :func:`~mrtpp.sources.families.family_seed` of (map, family, spec,
``k``), so every machine draws the same instance, and its cost matrices are built with the grid's
planner. A draw of the paper's family is named by its spec (``T200R50``), of another family
``<family>-<spec>`` (``clustered-T200R20``); the same name in two groups is the same draw.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import ClassVar

from mrtpp.core.errors import InputError, shown
from mrtpp.core.problem import Problem
from mrtpp.maps import PolygonMap, load_map
from mrtpp.sources.base import BuildMatrices, Grid, SourcedProblem
from mrtpp.sources.families import PAPER_FAMILY, TASK_LIMIT_KEPT, draw_family, family_names, family_seed
from mrtpp.sources.scenario import Instance, parse_spec

KEY = "instances"
"""The group key of this source (its name in :data:`mrtpp.core.registry.INSTANCE_SOURCES`)."""


@lru_cache(maxsize=8)
def _map(spec: str) -> PolygonMap:
    """The grid's map, loaded once per process (every cell of a grid draws on it)."""
    return load_map(spec)


@dataclass(frozen=True)
class Draws:
    """Random draws of ``family`` for each of ``specs`` (module docstring)."""

    specs: tuple[str, ...]
    family: str = PAPER_FAMILY
    options: ClassVar[frozenset[str]] = frozenset({"family"})

    @classmethod
    def from_table(cls, table: dict, base: Path, where: str) -> "Draws":
        specs = table[KEY]
        if not isinstance(specs, list) or not all(isinstance(spec, str) for spec in specs):
            raise InputError(f"{where}: '{KEY}' must be a list of specs such as T200R50")
        for spec in specs:
            parse_spec(spec)
        family = table.get("family", PAPER_FAMILY)
        if family not in family_names():
            raise InputError(f"{where}: unknown family {shown(family)} (known: {', '.join(family_names())})")
        return cls(tuple(specs), family)

    @classmethod
    def from_dict(cls, data: dict) -> "Draws":
        return cls(tuple(data[KEY]), data.get("family", PAPER_FAMILY))

    def to_dict(self) -> dict:
        """``instances``, and ``family`` unless it is the paper's (a grid of the paper's draws is stored as
        before there were families)."""
        return {KEY: list(self.specs), **({"family": self.family} if self.family != PAPER_FAMILY else {})}

    def name(self, spec: str) -> str:
        """The name the draws of ``spec`` are stored under."""
        return spec if self.family == PAPER_FAMILY else f"{self.family}-{spec}"

    def cells(self, trials: int) -> list[tuple[str, int]]:
        return [(self.name(spec), trial) for spec in self.specs for trial in range(trials)]

    def origin(self, instance: str) -> str:
        return f"the draws of family '{self.family}'"

    def validate(self, grid: Grid) -> None:
        """Every spec's task count within the robots' capacity (in the families that keep the grid's
        ``max_tasks``), and the largest spec's first trial drawn: a map that cannot hold it (no depot area
        the family needs, too crowded) fails here rather than after the store was opened."""
        specs = [parse_spec(spec) for spec in self.specs]
        if not specs:
            return
        if self.family in TASK_LIMIT_KEPT:
            for spec in specs:
                if spec.n_robots * grid.max_tasks < spec.n_tasks:
                    raise InputError(f"{spec.name}: {spec.n_robots} robots x max_tasks {grid.max_tasks} cannot "
                                     f"take {spec.n_tasks} tasks")
        largest = max(specs, key=lambda spec: (spec.n_tasks + spec.n_robots, spec.n_tasks))
        self._draw(grid, largest.name, 0)

    def _spec(self, instance: str) -> str:
        return next(spec for spec in self.specs if self.name(spec) == instance)

    def _draw(self, grid: Grid, spec: str, trial: int):
        pmap = _map(grid.map)
        seed = family_seed(pmap.name, self.family, spec, trial)
        return pmap, seed, draw_family(pmap, self.family, spec, seed, robot_radius_m=grid.robot_radius_m,
                                       max_tasks=grid.max_tasks, max_distance_m=grid.max_distance_m)

    def drawn(self, instance: str, trial: int, grid: Grid) -> Instance:
        """Trial ``trial`` of ``instance``: its depots and tasks drawn again, no matrices built."""
        return self._draw(grid, self._spec(instance), trial)[2].instance

    def problem(self, instance: str, trial: int, grid: Grid, build: BuildMatrices) -> SourcedProblem:
        """Trial ``trial`` of ``instance`` drawn, its matrices built, the family's limits and the grid's bids."""
        pmap, seed, draw = self._draw(grid, self._spec(instance), trial)
        matrices = build(draw.instance)
        problem = Problem.from_matrices(
            f"{instance}-t{trial}", draw.instance.robots, draw.instance.tasks, matrices.C_rt, matrices.C_t,
            matrices.C_tr, max_tasks=draw.max_tasks, max_distance=draw.max_distance_m, discount=grid.discount,
            distance_unit=grid.distance_unit_m, map=pmap.name)
        return SourcedProblem(problem, seed, matrices.build_time_s, f"{pmap.name}:{grid.planner}:{problem.name}")

    @property
    def spread_report(self) -> bool:
        """A family other than the paper's is there to tell solvers apart: the report compares them per instance."""
        return self.family != PAPER_FAMILY
