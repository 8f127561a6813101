"""Benchmark grids: ``mrtpp/scenarios/*.toml`` files and the options of ``mrtpp bench``.

A grid is the map, the planner that builds the cost matrices, the problem parameters (Section V-B: 15
tasks and 15 km per robot, discount 0.95, bids in km), the failure limit and its penalty (600 s, 30 km),
the anytime search budget of the min-max baselines, the solvers and the instance groups.

A grid's identity is its name plus every setting that changes results (:data:`IDENTITY_FIELDS`, the map
by its content); trials, solvers and instances only extend a grid. A group's instances come from the
instance sources its keys name (:mod:`mrtpp.sources.base`): ``instances`` draws, ``problems`` files, or a
source of your own. :func:`grid_name` gives a grid run with other settings than its scenario file a name
of its own, so its tables never overwrite another's.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import NamedTuple

from functools import lru_cache

from mrtpp.core import registry
from mrtpp.core.study import check_kind, read_scenario
from mrtpp.core.data import SCENARIO_DIR  # noqa: F401 (where a bare scenario name is looked up)
from mrtpp.core.digests import json_digest
from mrtpp.core.errors import InputError
from mrtpp.maps import load_map, map_to_dict
from mrtpp.sources.base import Source
from mrtpp.sources.scenario import parse_spec
from mrtpp.core.solver import declared
from mrtpp.core.stopping import StoppingRule

BUDGET_SHARE_OF_LIMIT = 0.8  # a budget not given on the command line is fitted to at most this share of the limit
IDENTITY_FIELDS = ("map", "planner", "robot_radius_m", "time_limit_s", "budget_s", "penalty_m", "max_tasks",
                   "max_distance_m", "discount", "distance_unit_m")


@lru_cache(maxsize=32)
def map_digest(spec: str) -> str:
    """Content hash of the map ``spec`` names (geometry and areas, not its name or file path)."""
    geometry = map_to_dict(load_map(spec))
    geometry.pop("name", None)
    return json_digest(geometry, default=float)


@dataclass(frozen=True)
class SolverEntry:
    """One solver column: a registry name, its constructor settings and the label shown in tables."""

    name: str
    label: str
    settings: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Group:
    """A named list of instances (Table I has two), from one or more instance sources.

    Each source is built from the keys of the group's ``[[groups]]`` entry that name it (``instances``
    draws, ``problems`` files, :data:`mrtpp.core.registry.INSTANCE_SOURCES`); the group's instances are
    theirs, source by source.
    """

    name: str
    sources: tuple[Source, ...]

    @classmethod
    def of(cls, name: str, **table) -> "Group":
        """The group a ``[[groups]]`` entry of these keys makes (relative paths from the current folder),
        e.g. ``Group.of("g", instances=["T8R2"])``."""
        return group_from_table({"name": name, **table}, Path("."), f"group '{name}'")

    def names(self) -> list[str]:
        """Every instance name of the group, source by source."""
        return [instance for source in self.sources for instance, _ in source.cells(1)]

    def to_dict(self) -> dict:
        """The group's stored form: its name and every source's keys."""
        data = {"name": self.name}
        for source in self.sources:
            data.update(source.to_dict())
        return data


def _source_keys(classes: dict[str, type], name: str, data: dict) -> dict:
    """The keys of group entry ``data`` that source ``name`` takes: its own and those of its options given."""
    return {key: data[key] for key in (name, *sorted(classes[name].options)) if key in data}


def group_from_table(data, base: Path, where: str) -> Group:
    """The group of a scenario's ``[[groups]]`` entry ``data`` (relative paths relative to ``base``).

    Raises
    ------
    InputError
        ``data`` names no source, has a key no registered source takes, an option whose source it does not
        name, or a source rejects its keys (naming ``where``).
    """
    classes = registry.sources.loaded()
    if not isinstance(data, dict) or not any(name in data for name in classes):
        raise InputError(f"{where}: every [[groups]] entry needs " + " or ".join(f"'{name}'" for name in classes))
    owners = {option: name for name in reversed(list(classes)) for option in classes[name].options}
    chosen = [name for name in classes if name in data]
    for key in data:
        if key == "name" or key in chosen:
            continue
        if key not in owners:
            raise InputError(f"{where}: unknown key '{key}' in a [[groups]] entry (known: name, "
                             f"{', '.join([*classes, *sorted(owners)])})")
        if not any(key in classes[name].options for name in chosen):
            raise InputError(f"{where}: '{key}' applies to '{owners[key]}'; this group has none")
    sources = tuple(classes[name].from_table(_source_keys(classes, name, data), base, where) for name in chosen)
    return Group(str(data.get("name", "")), sources)


def group_from_dict(data: dict) -> Group:
    """Inverse of :meth:`Group.to_dict`: the stored group's sources, each from its stored keys, unchecked.

    Raises
    ------
    InputError
        The stored group has a key of no registered source (a plug-in that is not registered now).
    """
    classes = registry.sources.loaded()
    owned = set(classes) | {option for cls in classes.values() for option in cls.options}
    unknown = sorted(set(data) - owned - {"name"})
    if unknown:
        raise InputError(f"stored group '{data.get('name', '')}': key '{unknown[0]}' of no registered instance "
                         "source (is its plug-in registered?)")
    return Group(data["name"], tuple(classes[name].from_dict(_source_keys(classes, name, data))
                                     for name in classes if name in data))


class RunKey(NamedTuple):
    """What one run of a grid is stored under: the store's key (``runs`` primary key, :data:`store.KEY`)."""

    instance: str
    trial: int
    solver: str  # the entry's label
    config_hash: str

    @classmethod
    def of(cls, row) -> "RunKey":
        """The key of a stored row."""
        return cls(row["instance"], row["trial"], row["solver"], row["config_hash"])


@dataclass(frozen=True)
class GridCell:
    """One cell of a grid: a group's instance, a trial and a solver column, and the key its run is stored under."""

    group: str
    entry: SolverEntry
    key: RunKey
    source: Source = field(compare=False, repr=False)
    """The instance source that makes the cell's problem."""

    @property
    def instance(self) -> str:
        return self.key.instance

    @property
    def trial(self) -> int:
        return self.key.trial


@dataclass(frozen=True)
class BenchConfig:
    """Everything that defines a benchmark grid."""

    name: str
    groups: tuple[Group, ...]
    solvers: tuple[SolverEntry, ...]
    map: str = "large"
    planner: str = "ovs"
    robot_radius_m: float = 2.5
    trials: int = 10
    time_limit_s: float = 600.0
    grace_s: float = 5.0
    penalty_m: float = 30000.0
    budget_s: float = 10.0
    max_tasks: int = 15
    max_distance_m: float = 15000.0
    discount: float = 0.95
    distance_unit_m: float = 1000.0

    def group_instances(self) -> dict[str, list[str]]:
        """Each group's name and its instances, in the order the grid lists them (the tables' row order)."""
        return {group.name: group.names() for group in self.groups}

    def cells(self) -> list[GridCell]:
        """Every cell of the grid, the one enumeration: group by group, instance, trial, then solver.

        An instance listed in several groups (Table I's T200R50) is the same draw, so the same keys,
        in each: its cells appear once per group.
        """
        hashes = [(entry, self.config_hash(entry)) for entry in self.solvers]
        return [GridCell(group.name, entry, RunKey(instance, trial, entry.label, config_hash), source)
                for group in self.groups for source in group.sources
                for instance, trial in source.cells(self.trials) for entry, config_hash in hashes]

    def solver_settings(self, entry: SolverEntry) -> dict:
        """The settings a run of ``entry`` is stored and digested with: its constructor settings, plus the
        search budget ``budget_s`` for solvers that take one (given to the solver by :meth:`solve_terms`)."""
        settings = dict(entry.settings)
        if declared(registry.task_solver(entry.name), "anytime"):
            settings.setdefault("budget_s", self.budget_s)
        return settings

    def solve_terms(self, settings: dict) -> tuple[dict, StoppingRule]:
        """What the solver of a run with ``settings`` (:meth:`solver_settings`) is given: its constructor
        settings, and its stopping rule of the grid's failure limit and the run's search budget.

        Raises
        ------
        InputError
            A search budget that is not a positive number of seconds.
        """
        constructor = dict(settings)
        return constructor, StoppingRule(self.time_limit_s, constructor.pop("budget_s", None))

    def config_hash(self, entry: SolverEntry) -> str:
        """Hash of everything that can change a run's outcome besides the instance and trial.

        The map enters by its content, so two files with the same name never share rows, and the same
        geometry under another path does.
        """
        return json_digest({
            "solver": entry.name, "settings": self.solver_settings(entry), "map": map_digest(self.map),
            "planner": self.planner, "radius": self.robot_radius_m, "limit": self.time_limit_s,
            "penalty": self.penalty_m, "max_tasks": self.max_tasks, "max_distance": self.max_distance_m,
            "discount": self.discount, "unit": self.distance_unit_m,
        })

    def identity(self) -> str:
        """Digest of the grid's name and every setting that changes results (:data:`IDENTITY_FIELDS`)."""
        values = {key: getattr(self, key) for key in IDENTITY_FIELDS}
        values["map"] = map_digest(self.map)
        return json_digest({"name": self.name, **values})


_SCALARS = {"name": str, "map": str, "planner": str, "robot_radius_m": float, "trials": int,
            "time_limit_s": float, "grace_s": float, "penalty_m": float, "budget_s": float,
            "max_tasks": int, "max_distance_m": float, "discount": float, "distance_unit_m": float}


def load_config(path: str | Path) -> BenchConfig:
    """Read a benchmark grid's scenario file (see :func:`read_scenario`)."""
    path, data = read_scenario(path)
    check_kind(path, data, "grid", "scaling")  # a scaling study's file is a grid's
    unknown = sorted(set(data) - set(_SCALARS) - {"kind", "groups", "solvers"})
    if unknown:
        raise InputError(f"{path}: unknown key '{unknown[0]}'")
    values = {}
    for key, kind in _SCALARS.items():
        if key in data:
            try:
                values[key] = kind(data[key])
            except (TypeError, ValueError):
                raise InputError(f"{path}: '{key}' must be a {kind.__name__}") from None
    groups = tuple(group_from_table(g, path.parent, str(path)) for g in data.get("groups", []))
    solvers = tuple(_solver(path, s) for s in data.get("solvers", []))
    if not groups or not solvers:
        raise InputError(f"{path}: needs at least one [[groups]] and one [[solvers]] entry")
    return _checked(BenchConfig(name=values.pop("name", path.stem), groups=groups, solvers=solvers, **values), path)


def _solver(path: Path, data: dict) -> SolverEntry:
    if not isinstance(data, dict) or "name" not in data:
        raise InputError(f"{path}: every [[solvers]] entry needs 'name'")
    name = str(data["name"])
    registry.task_solver(name)
    return SolverEntry(name, str(data.get("label", name)), dict(data.get("settings", {})))


def _checked(config: BenchConfig, source) -> BenchConfig:
    if config.trials < 1:
        raise InputError(f"{source}: trials must be at least 1")
    if not (config.time_limit_s > 0 and config.budget_s > 0):
        raise InputError(f"{source}: time_limit_s and budget_s must be positive")
    for key in ("robot_radius_m", "penalty_m", "max_distance_m", "distance_unit_m"):
        if not getattr(config, key) > 0:
            raise InputError(f"{source}: {key} must be positive, got {getattr(config, key)!r}")
    if not config.grace_s >= 0:
        raise InputError(f"{source}: grace_s must not be negative, got {config.grace_s!r}")
    if config.max_tasks < 1:
        raise InputError(f"{source}: max_tasks must be at least 1, got {config.max_tasks!r}")
    if not 0 < config.discount < 1:
        raise InputError(f"{source}: discount must lie in (0, 1), got {config.discount!r}")
    if config.budget_s >= config.time_limit_s:
        raise InputError(f"{source}: budget_s ({config.budget_s:g} s) must stay below the failure limit "
                         f"time_limit_s ({config.time_limit_s:g} s)")
    return config


def solver_entries(text: str) -> tuple[SolverEntry, ...]:
    """``--solvers a,b`` or ``all`` (every registered task solver)."""
    if text.strip() == "all":
        names = sorted(registry.solvers.names())
    else:
        names = [name.strip() for name in text.split(",") if name.strip()]
    for name in names:
        registry.task_solver(name)
    return tuple(SolverEntry(name, name) for name in names)


def fitted_budget_s(budget_s: float, time_limit_s: float) -> float:
    """``budget_s``, lowered to :data:`BUDGET_SHARE_OF_LIMIT` of the limit if it would not fit under it."""
    return min(budget_s, BUDGET_SHARE_OF_LIMIT * time_limit_s)


def with_overrides(config: BenchConfig, **overrides) -> tuple[BenchConfig, str | None]:
    """A copy of ``config`` with the command-line options that were given (``None`` = keep).

    A budget that was not given is fitted under the limit (:func:`fitted_budget_s`); the second value
    is then one line telling the user so (else ``None``). A budget given at or over the limit stays an
    error.
    """
    given = {key: value for key, value in overrides.items() if value is not None}
    note = None
    if "budget_s" not in given:
        limit_s = given.get("time_limit_s", config.time_limit_s)
        fitted = fitted_budget_s(config.budget_s, limit_s)
        if fitted != config.budget_s:
            given["budget_s"] = fitted
            note = (f"search budget of the anytime solvers fitted under the {limit_s:g} s limit: {fitted:g} s "
                    f"(the scenario's {config.budget_s:g} s would not fit; give --budget to choose)")
    return _checked(replace(config, **given), "command line"), note


def bench_grid(spec: str, *, solvers: str | None = None, **overrides) -> tuple[BenchConfig, BenchConfig, str | None]:
    """``mrtpp bench SPEC``: ``(config, defaults, note)`` of the grid ``bench-<SPEC>``.

    ``defaults`` is the ``bench`` scenario for that one spec, ``config`` it with the command-line options
    (``solvers`` as ``--solvers`` takes them, :func:`solver_entries`; the others as :func:`with_overrides`
    takes them, ``None`` = keep) and ``note`` the line :func:`with_overrides` may give.
    """
    name = parse_spec(spec).name
    defaults = replace(load_config("bench"), name=f"bench-{name}", groups=(Group.of("", instances=[name]),))
    config, note = with_overrides(defaults, **overrides, solvers=solver_entries(solvers) if solvers else None)
    return config, defaults, note


def grid_name(config: BenchConfig, defaults: BenchConfig) -> str:
    """``config.name`` plus a readable token for every identity setting that differs from ``defaults``.

    ``defaults`` is the scenario file the grid came from; the same settings give the same name. For
    example ``bench-T200R50`` run with ``--map medium --time-limit 60`` is ``bench-T200R50-medium-limit60s``.
    A budget is named only when it differs from the one its limit implies (:func:`fitted_budget_s`).
    """
    tokens = []
    if map_digest(config.map) != map_digest(defaults.map):
        tokens.append(Path(config.map).stem if config.map.endswith(".json") else config.map)
    implied_budget_s = fitted_budget_s(defaults.budget_s, config.time_limit_s)
    named = [("planner", "{}", 1.0), ("robot_radius_m", "r{:g}m", 1.0), ("time_limit_s", "limit{:g}s", 1.0),
             ("penalty_m", "penalty{:g}km", 1000.0), ("max_tasks", "cap{}", 1), ("max_distance_m", "dmax{:g}km", 1000.0),
             ("discount", "discount{:g}", 1.0), ("distance_unit_m", "unit{:g}m", 1.0)]
    for key, template, per_unit in named:
        value = getattr(config, key)
        if value != getattr(defaults, key):
            tokens.append(template.format(value if per_unit == 1 else value / per_unit))
    if config.budget_s != implied_budget_s:
        tokens.append(f"budget{config.budget_s:g}s")
    return "-".join([config.name, *tokens])


def validate_grid(config: BenchConfig) -> None:
    """Check everything a grid needs before anything is written: map, planner, solvers, instances.

    Each instance source checks its own (:meth:`~mrtpp.sources.base.Source.validate`): a drawing source
    draws its largest instance's first trial, so a map that cannot hold the grid's instances (no depot area,
    too crowded) fails here rather than after the store was opened; a file source reads its files.

    Raises
    ------
    InputError
        The map cannot be read, a planner or solver is unknown, one instance name comes from two origins
        (two files, a file and a draw), or a source cannot make its instances (a map that cannot hold them,
        an instance that needs more tasks than its robots may take, an unreadable file).
    """
    load_map(config.map)
    registry.path_planner(config.planner)
    for entry in config.solvers:
        registry.task_solver(entry.name)
    origins: dict[str, str] = {}
    for source in (source for group in config.groups for source in group.sources):
        for instance, _ in source.cells(1):
            origin = source.origin(instance)
            if origins.setdefault(instance, origin) != origin:
                raise InputError(f"instance '{instance}' comes from {origins[instance]} and from {origin}; "
                                 "rename one")
    for source in (source for group in config.groups for source in group.sources):
        source.validate(config)


def grid_rows(config: BenchConfig, rows: list[dict]) -> list[dict]:
    """The stored rows that belong to ``config``'s grid (same instances, trials, solvers and settings).

    An instance listed in several groups (Table I's T200R50) is the same draw in each: its rows appear
    once per group, with that group's name.
    """
    wanted: dict[RunKey, list[str]] = {}
    for cell in config.cells():
        wanted.setdefault(cell.key, []).append(cell.group)
    picked = []
    for row in rows:
        for group in wanted.get(RunKey.of(row), []):
            picked.append({**row, "grp": group})
    return picked


def config_to_dict(config: BenchConfig) -> dict:
    """A JSON-ready form of ``config`` (stored with the runs so reports need no scenario file)."""
    data = asdict(replace(config, groups=()))
    data["groups"] = [group.to_dict() for group in config.groups]
    return data


def extended_grid(stored: dict, new: dict) -> dict:
    """The stored grid ``stored`` extended by a run of the same settings ``new`` (both
    :func:`config_to_dict` forms): its solvers, groups and every list of a group (its draws' specs, its
    problem files) first, then the new ones; the larger trial count. A run of some solvers, or of fewer
    trials, never shrinks the grid."""
    merged = {**new, "trials": max(stored["trials"], new["trials"])}
    labels = {solver["label"] for solver in stored["solvers"]}
    merged["solvers"] = stored["solvers"] + [solver for solver in new["solvers"] if solver["label"] not in labels]
    groups = {group["name"]: dict(group) for group in stored["groups"]}
    for group in new["groups"]:
        if group["name"] not in groups:
            groups[group["name"]] = group
            continue
        known = groups[group["name"]]
        for key, value in group.items():
            if isinstance(value, list):
                items = list(known.get(key, ()))
                items += [item for item in value if item not in items]
                if items:
                    known[key] = items
    merged["groups"] = list(groups.values())
    return merged


def config_from_dict(data: dict) -> BenchConfig:
    """Inverse of :func:`config_to_dict`."""
    data = dict(data)
    groups = tuple(group_from_dict(group) for group in data.pop("groups"))
    solvers = tuple(SolverEntry(s["name"], s["label"], dict(s["settings"])) for s in data.pop("solvers"))
    return BenchConfig(groups=groups, solvers=solvers, **data)
