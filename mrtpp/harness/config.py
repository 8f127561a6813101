"""Benchmark grids: ``mrtpp/scenarios/*.toml`` files and the options of ``mrtpp bench``.

A grid is the map, the planner that builds the cost matrices, the problem parameters (Section V-B: 15
tasks and 15 km per robot, discount 0.95, bids in km), the failure limit and its penalty (600 s, 30 km),
the anytime search budget of the min-max baselines, the solvers and the instance groups.

A grid's identity is its name plus every setting that changes results (:data:`IDENTITY_FIELDS`, the map
by its content); trials, solvers and instances only extend a grid. :func:`grid_name` gives a grid run
with other settings than its scenario file a name of its own, so its tables never overwrite another's.
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import NamedTuple

from functools import lru_cache

from mrtpp.core import registry
from mrtpp.core.study import check_kind, read_scenario
from mrtpp.core.data import SCENARIO_DIR  # noqa: F401 (where a bare scenario name is looked up)
from mrtpp.core.digests import json_digest
from mrtpp.core.errors import InputError, shown
from mrtpp.maps import load_map, map_to_dict
from mrtpp.sources.families import PAPER_FAMILY, TASK_LIMIT_KEPT, draw_family, family_names, family_seed
from mrtpp.sources.formats import instance_format, read_instance
from mrtpp.core.problem import PROBLEM_FORMAT, Problem, load_problem
from mrtpp.sources.scenario import derive_seed, draw_instance, is_spec, parse_spec
from mrtpp.core.solver import declared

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
    """A named list of instances (Table I has two), from two sources.

    ``instances``: random draws on the grid's map, one per trial (``T200R50`` specs, seeds from map, spec
    and trial). ``problems``: instance files (their paths, a folder already listed) of any format
    :func:`mrtpp.sources.formats.read_instance` reads (``mrtpp-problem/1``, TSPLIB, the min-max mTSP text
    format), each one fixed problem run as trial 0 under its file name (the stem) with its own points,
    matrices and limits; ``read`` holds the reader's options for the files that are not
    ``mrtpp-problem/1`` (``robots``, ``depots``, ``real_distances``, ``max_tasks``, ``max_distance``).
    """

    name: str
    instances: tuple[str, ...]
    problems: tuple[str, ...] = ()
    read: dict = field(default_factory=dict)
    published: dict = field(default_factory=dict)
    """``{"file": CSV path, "source": who published}``: the best published largest route of problem files
    (CSV columns ``file`` and ``best_published``), offered to the registry as :class:`~mrtpp.store.best_known.Published`."""
    family: str = PAPER_FAMILY
    """The instance family its ``instances`` are drawn from (:mod:`mrtpp.sources.families`); a draw of another
    family than the paper's is named ``<family>-<spec>``, e.g. ``clustered-T200R20``."""

    def read_problem(self, path: str) -> Problem:
        """The problem of one of the group's files, read with the group's options."""
        return read_problem(path, self.read)

    def instance_name(self, spec: str) -> str:
        """The name a drawn instance of this group is stored under."""
        return spec if self.family == PAPER_FAMILY else f"{self.family}-{spec}"

    def names(self) -> list[str]:
        """Every instance name of the group: the draws, then the problem files' stems."""
        return [self.instance_name(spec) for spec in self.instances] + [problem_name(path) for path in self.problems]


PROBLEM_SUFFIXES = (".json", ".txt", ".tsp", ".atsp", ".tsp.gz", ".atsp.gz")
"""What a problem folder's files are listed by."""
READ_OPTIONS = ("robots", "depots", "real_distances", "max_tasks", "max_distance")


def problem_name(path: str) -> str:
    """The instance name of a problem file in a grid: its file name without its suffixes."""
    name = Path(path).name
    suffix = next((s for s in sorted(PROBLEM_SUFFIXES, key=len, reverse=True) if name.endswith(s)), "")
    return name[:len(name) - len(suffix)] if suffix else Path(path).stem


def read_problem(path: str, options: dict) -> Problem:
    """``path`` as a problem: an ``mrtpp-problem/1`` file as it stands, another format with ``options``."""
    if instance_format(path) == PROBLEM_FORMAT:
        return load_problem(path)
    return read_instance(path, **options)


def _natural(path: Path) -> list:
    """Sort key: the file name with its runs of digits as numbers (``mtsp51_10`` after ``mtsp51_5``)."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path.name)]


def problem_files(base: Path, items, source) -> tuple[str, ...]:
    """The problem files ``items`` name (files, or folders of ``*.json``), relative to ``base``, in order."""
    if not isinstance(items, list) or not all(isinstance(item, str) for item in items):
        raise InputError(f"{source}: 'problems' must be a list of problem files or folders")
    found = []
    for item in items:
        path = Path(item) if Path(item).is_absolute() else base / item
        if path.is_dir():
            listed = sorted((p for p in path.iterdir() if p.is_file() and p.name.endswith(PROBLEM_SUFFIXES)),
                            key=_natural)
            if not listed:
                raise InputError(f"{source}: problem folder '{item}' holds no instance file "
                                 f"({', '.join(PROBLEM_SUFFIXES)})")
            found += listed
        elif path.is_file():
            found.append(path)
        else:
            raise InputError(f"{source}: no problem file or folder '{item}'")
    return tuple(str(path) for path in found)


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
    problem: str | None = None
    """The problem file of a cell from a problem source (``None``: a random draw on the map)."""
    spec: str | None = None
    """The ``T<tasks>R<robots>`` spec of a drawn cell, drawn from ``family``."""
    family: str = PAPER_FAMILY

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
        cells = []
        for group in self.groups:
            cells += [GridCell(group.name, entry, RunKey(group.instance_name(spec), trial, entry.label, config_hash),
                               spec=spec, family=group.family)
                      for spec in group.instances for trial in range(self.trials) for entry, config_hash in hashes]
            cells += [GridCell(group.name, entry, RunKey(problem_name(path), 0, entry.label, config_hash), path)
                      for path in group.problems for entry, config_hash in hashes]
        return cells

    def solver_settings(self, entry: SolverEntry) -> dict:
        """Constructor settings of ``entry``, plus the search budget for solvers that take one."""
        settings = dict(entry.settings)
        if declared(registry.task_solver(entry.name), "anytime"):
            settings.setdefault("budget_s", self.budget_s)
        return settings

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
    groups = tuple(_group(path, g) for g in data.get("groups", []))
    solvers = tuple(_solver(path, s) for s in data.get("solvers", []))
    if not groups or not solvers:
        raise InputError(f"{path}: needs at least one [[groups]] and one [[solvers]] entry")
    return _checked(BenchConfig(name=values.pop("name", path.stem), groups=groups, solvers=solvers, **values), path)


def _group(path: Path, data: dict) -> Group:
    if not isinstance(data, dict) or not ("instances" in data or "problems" in data):
        raise InputError(f"{path}: every [[groups]] entry needs 'instances' or 'problems'")
    specs = tuple(str(spec) for spec in data.get("instances", []))
    for spec in specs:
        parse_spec(spec)
    problems = problem_files(path.parent, data["problems"], path) if "problems" in data else ()
    read = data.get("read", {})
    if not isinstance(read, dict) or set(read) - set(READ_OPTIONS):
        raise InputError(f"{path}: 'read' takes {', '.join(READ_OPTIONS)}")
    if read and not problems:
        raise InputError(f"{path}: 'read' applies to 'problems' files; this group has none")
    published = data.get("published", {})
    if published:
        if not (isinstance(published, dict) and set(published) == {"file", "source"} and problems):
            raise InputError(f"{path}: 'published' takes file (a CSV of file, best_published) and source, "
                             "in a group with 'problems'")
        csv_path = Path(published["file"])
        csv_path = csv_path if csv_path.is_absolute() else path.parent / csv_path
        if not csv_path.is_file():
            raise InputError(f"{path}: no published-values file '{published['file']}'")
        published = {"file": str(csv_path), "source": str(published["source"])}
    family = data.get("family", PAPER_FAMILY)
    if family not in family_names():
        raise InputError(f"{path}: unknown family {shown(family)} (known: {', '.join(family_names())})")
    if family != PAPER_FAMILY and not specs:
        raise InputError(f"{path}: 'family' applies to 'instances' draws; this group has none")
    return Group(str(data.get("name", "")), specs, problems, dict(read), dict(published), family)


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
        names = sorted(registry.TASK_SOLVERS)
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
    defaults = replace(load_config("bench"), name=f"bench-{name}", groups=(Group("", (name,)),))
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

    The largest instance's first trial is drawn, so a map that cannot hold the grid's instances (no depot
    area, too crowded) fails here rather than after the store was opened.

    Raises
    ------
    InputError
        The map cannot be read or cannot hold an instance (no depot area, too crowded), a planner or
        solver is unknown, or an instance needs more tasks than its robots may take
        (``robots * max_tasks < tasks``).
    """
    pmap = load_map(config.map)
    registry.path_planner(config.planner)
    for entry in config.solvers:
        registry.task_solver(entry.name)
    draws = [(group.family, parse_spec(spec)) for group in config.groups for spec in group.instances]
    specs = [spec for family, spec in draws if family == PAPER_FAMILY]
    for family, spec in draws:
        if family in TASK_LIMIT_KEPT and spec.n_robots * config.max_tasks < spec.n_tasks:
            raise InputError(f"{spec.name}: {spec.n_robots} robots x max_tasks {config.max_tasks} cannot take "
                             f"{spec.n_tasks} tasks")
    files = {}
    group_of = {path: group for group in config.groups for path in group.problems}
    for path in (path for group in config.groups for path in group.problems):
        if files.setdefault(problem_name(path), path) != path:
            raise InputError(f"problem files {files[problem_name(path)]} and {path} share the instance name "
                             f"'{problem_name(path)}'")
        if is_spec(problem_name(path)):
            raise InputError(f"problem file {path}: a name such as '{problem_name(path)}' is a random draw's; "
                             "rename the file")
        group_of[path].read_problem(path)
    drawn = {group.instance_name(spec) for group in config.groups for spec in group.instances}
    clash = sorted(set(files) & drawn)
    if clash:
        raise InputError(f"problem file {files[clash[0]]}: its name '{clash[0]}' is also a drawn instance")
    if specs:
        largest = max(specs, key=lambda spec: (spec.n_tasks + spec.n_robots, spec.n_tasks))
        draw_instance(pmap, largest, derive_seed(pmap.name, largest.name, 0), robot_radius_m=config.robot_radius_m)
    for family in sorted({family for family, _ in draws} - {PAPER_FAMILY}):
        largest = max((spec for f, spec in draws if f == family), key=lambda spec: (spec.n_tasks + spec.n_robots,
                                                                                     spec.n_tasks))
        draw_family(pmap, family, largest, family_seed(pmap.name, family, largest.name, 0),
                    robot_radius_m=config.robot_radius_m, max_tasks=config.max_tasks,
                    max_distance_m=config.max_distance_m)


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
    data = asdict(config)
    for group in data["groups"]:
        for key in ("problems", "read", "published"):
            if not group[key]:
                del group[key]  # a grid of random draws is stored as before problem sources
        if group["family"] == PAPER_FAMILY:
            del group["family"]
    return data


def extended_grid(stored: dict, new: dict) -> dict:
    """The stored grid ``stored`` extended by a run of the same settings ``new`` (both
    :func:`config_to_dict` forms): its solvers, groups, instances and problem files first, then the new
    ones; the larger trial count. A run of some solvers, or of fewer trials, never shrinks the grid."""
    merged = {**new, "trials": max(stored["trials"], new["trials"])}
    labels = {solver["label"] for solver in stored["solvers"]}
    merged["solvers"] = stored["solvers"] + [solver for solver in new["solvers"] if solver["label"] not in labels]
    groups = {group["name"]: dict(group) for group in stored["groups"]}
    for group in new["groups"]:
        if group["name"] not in groups:
            groups[group["name"]] = group
            continue
        known = groups[group["name"]]
        for key in ("instances", "problems"):
            items = list(known.get(key, ()))
            items += [item for item in group.get(key, ()) if item not in items]
            if items:
                known[key] = items
    merged["groups"] = list(groups.values())
    return merged


def config_from_dict(data: dict) -> BenchConfig:
    """Inverse of :func:`config_to_dict`."""
    data = dict(data)
    groups = tuple(Group(g["name"], tuple(g["instances"]), tuple(g.get("problems", ())), dict(g.get("read", {})),
                         dict(g.get("published", {})), g.get("family", PAPER_FAMILY)) for g in data.pop("groups"))
    solvers = tuple(SolverEntry(s["name"], s["label"], dict(s["settings"])) for s in data.pop("solvers"))
    return BenchConfig(groups=groups, solvers=solvers, **data)
