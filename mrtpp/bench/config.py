"""Benchmark grids: ``scenarios/*.toml`` files and the options of ``mrtpp bench``.

A grid is the map, the planner that builds the cost matrices, the problem parameters (Section V-B: 15
tasks and 15 km per robot, discount 0.95, bids in km), the failure limit and its penalty (600 s, 30 km),
the anytime search budget of the min-max baselines, the solvers and the instance groups.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

from mrtpp import registry
from mrtpp.errors import InputError
from mrtpp.scenario import parse_spec

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"


@dataclass(frozen=True)
class SolverEntry:
    """One solver column: a registry name, its constructor settings and the label shown in tables."""

    name: str
    label: str
    settings: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Group:
    """A named list of instance specs (Table I has two)."""

    name: str
    instances: tuple[str, ...]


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

    def solver_settings(self, entry: SolverEntry) -> dict:
        """Constructor settings of ``entry``, plus the search budget for solvers that take one."""
        settings = dict(entry.settings)
        if getattr(registry.task_solver(entry.name), "anytime", False):
            settings.setdefault("budget_s", self.budget_s)
        return settings

    def config_hash(self, entry: SolverEntry) -> str:
        """Hash of everything that can change a run's outcome besides the instance and trial."""
        blob = json.dumps({
            "solver": entry.name, "settings": self.solver_settings(entry), "map": self.map,
            "planner": self.planner, "radius": self.robot_radius_m, "limit": self.time_limit_s,
            "max_tasks": self.max_tasks, "max_distance": self.max_distance_m,
            "discount": self.discount, "unit": self.distance_unit_m,
        }, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


_SCALARS = {"name": str, "map": str, "planner": str, "robot_radius_m": float, "trials": int,
            "time_limit_s": float, "grace_s": float, "penalty_m": float, "budget_s": float,
            "max_tasks": int, "max_distance_m": float, "discount": float, "distance_unit_m": float}


def load_config(path: str | Path) -> BenchConfig:
    """Read a scenario file; a bare name such as ``table1`` means ``scenarios/table1.toml``."""
    path = Path(path)
    if not path.suffix and not path.exists():
        path = SCENARIO_DIR / f"{path}.toml"
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise InputError(f"{path}: cannot read scenario ({err})") from None
    unknown = sorted(set(data) - set(_SCALARS) - {"groups", "solvers"})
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
    if not isinstance(data, dict) or "instances" not in data:
        raise InputError(f"{path}: every [[groups]] entry needs 'instances'")
    specs = tuple(str(spec) for spec in data["instances"])
    for spec in specs:
        parse_spec(spec)
    return Group(str(data.get("name", "")), specs)


def _solver(path: Path, data: dict) -> SolverEntry:
    if not isinstance(data, dict) or "name" not in data:
        raise InputError(f"{path}: every [[solvers]] entry needs 'name'")
    name = str(data["name"])
    registry.task_solver(name)
    return SolverEntry(name, str(data.get("label", name)), dict(data.get("settings", {})))


def _checked(config: BenchConfig, source) -> BenchConfig:
    if config.trials < 1:
        raise InputError(f"{source}: trials must be at least 1")
    if config.time_limit_s <= 0 or config.budget_s <= 0:
        raise InputError(f"{source}: time_limit_s and budget_s must be positive")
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


def with_overrides(config: BenchConfig, **overrides) -> BenchConfig:
    """A copy of ``config`` with the command-line options that were given (``None`` = keep)."""
    given = {key: value for key, value in overrides.items() if value is not None}
    return _checked(replace(config, **given), "command line")


def config_to_dict(config: BenchConfig) -> dict:
    """A JSON-ready form of ``config`` (stored with the runs so reports need no scenario file)."""
    return asdict(config)


def config_from_dict(data: dict) -> BenchConfig:
    """Inverse of :func:`config_to_dict`."""
    data = dict(data)
    groups = tuple(Group(g["name"], tuple(g["instances"])) for g in data.pop("groups"))
    solvers = tuple(SolverEntry(s["name"], s["label"], dict(s["settings"])) for s in data.pop("solvers"))
    return BenchConfig(groups=groups, solvers=solvers, **data)
