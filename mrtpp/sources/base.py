"""The instance-source contract: where the instances of a grid's group come from.

A grid's ``[[groups]]`` entry lists its instances under the key of each source it uses: ``instances``
(random draws of an instance family on the grid's map, :mod:`mrtpp.sources.draws`), ``problems``
(instance files of any registered format, :mod:`mrtpp.sources.files`) or the name a source of your own is
registered under (:data:`mrtpp.core.registry.INSTANCE_SOURCES`, ``MRTPP_SOURCES``, entry-point group
``mrtpp.sources``). A group may use several sources; its instances are theirs, source by source in the
registry's order.

A source class satisfies :class:`Source`: built from the group's keys it takes (:meth:`Source.from_table`,
checked) or from its stored form (:meth:`Source.from_dict`, as the results store keeps the grid), it
lists its cells (:meth:`Source.cells`), checks before a run that it can give them (:meth:`Source.validate`)
and gives the problem of a cell (:meth:`Source.problem`): a draw with its cost matrices built by the
grid's planner, or a problem read from a file. What else a source may offer is declared, read with
:func:`declared`: ``spread_report`` (the grid's report compares the solvers instance by instance,
:mod:`mrtpp.report.spread`; default ``False``), ``published()`` (published reference values of its
problems, :class:`PublishedValue`; default none) and ``drawn(instance, trial, grid)`` (the depots and
tasks of a cell on the grid's map, without its matrices, an :class:`~mrtpp.sources.scenario.Instance`:
what a grid's route picture draws; default ``None``, a source whose instances are not on the grid's map).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, ClassVar, Protocol

from mrtpp.core.problem import Problem
from mrtpp.sources.costs import CostMatrices
from mrtpp.sources.scenario import Instance


class Grid(Protocol):
    """What a source is told of its grid (a :class:`mrtpp.harness.config.BenchConfig`); lengths in metres."""

    map: str
    planner: str
    robot_radius_m: float
    max_tasks: int
    max_distance_m: float
    discount: float
    distance_unit_m: float


BuildMatrices = Callable[[Instance], CostMatrices]
"""Builds (or loads from the cache) an instance's cost matrices with the grid's planner, workers and cache."""


@dataclass(frozen=True)
class SourcedProblem:
    """The problem of one cell and what the grid stores of how it was made.

    Attributes
    ----------
    problem : the problem every solver of the cell is given.
    seed : the seed it was drawn with (0 for a problem that is not drawn).
    matrix_time_s : seconds spent building its cost matrices (0 when it came with them).
    label : the name best-known solutions list it under, e.g. ``large:ovs:T200R50-t0`` or ``file:mtsp51_3``.
    """

    problem: Problem
    seed: int
    matrix_time_s: float
    label: str


@dataclass(frozen=True)
class PublishedValue:
    """A published reference value of one problem: the best largest route in the literature.

    Attributes
    ----------
    problem : the problem as the grid reads it (the value is keyed by its content).
    value_m : the published largest route, in the problem's length unit.
    rounding_m : half the last digit the value was published with.
    source : who published it.
    """

    problem: Problem
    value_m: float
    rounding_m: float
    source: str


class Source(Protocol):
    """The instances of one grid group under one key (module docstring)."""

    options: ClassVar[frozenset[str]]
    """The other keys of a ``[[groups]]`` entry it reads beside its own name (``family`` of ``instances``)."""

    @classmethod
    def from_table(cls, table: dict, base: Path, where: str) -> "Source":
        """The source of a scenario's group: ``table`` holds its own key and those of its :attr:`options`
        that were given, relative paths are relative to ``base``; an :class:`InputError` naming ``where``."""
        ...

    @classmethod
    def from_dict(cls, data: dict) -> "Source":
        """The source stored as ``data`` (:meth:`to_dict`), unchecked: files it names may be gone."""
        ...

    def to_dict(self) -> dict:
        """The JSON-ready keys of the group entry the source stands for, as the results store keeps them."""
        ...

    def cells(self, trials: int) -> list[tuple[str, int]]:
        """``(instance, trial)`` of every cell, instance by instance, for a grid of ``trials`` trials."""
        ...

    def origin(self, instance: str) -> str:
        """Where ``instance`` comes from (a draw, a file): one name from two origins is an error."""
        ...

    def validate(self, grid: Grid) -> None:
        """An :class:`InputError` unless every cell's problem can be made on ``grid``; run before anything is
        written, so it may draw or read the instances."""
        ...

    def problem(self, instance: str, trial: int, grid: Grid, build: BuildMatrices) -> SourcedProblem:
        """The problem of cell ``(instance, trial)`` on ``grid``, its matrices from ``build`` when it is drawn."""
        ...


def _no_published_values() -> list[PublishedValue]:
    """The ``published`` of a source that declares none."""
    return []


_DEFAULTS: dict[str, Any] = {"spread_report": False, "published": _no_published_values, "drawn": None}


def declared(source: Any, feature: str) -> Any:
    """The optional ``feature`` a source declares (module docstring), or the contract's default.

    ``published`` comes back as a callable: call ``declared(source, "published")()``; ``drawn`` as the
    bound method, or ``None`` when the source offers none.
    """
    try:
        default = _DEFAULTS[feature]
    except KeyError:
        raise ValueError(f"'{feature}' is not an optional feature of the source contract "
                         f"(known: {', '.join(_DEFAULTS)})") from None
    return getattr(source, feature, default)
