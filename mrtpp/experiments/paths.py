"""The path-planner experiment of the paper's Fig. 3 (Section V-A): time and length per planner and map.

For every map of the scenario (``mrtpp/scenarios/paths.toml``): draw ``tests`` seeded start/goal pairs
uniformly in the free part of the map's task area, keeping the pairs the exact planner connects (the
same pairs for every planner); then, planner by planner, plan each pair alone and time the ``plan``
call (after one untimed warm-up query; building the planner is not timed). The paper's rule: a query
slower than ``time_limit_ms`` (1499.99 ms) or without a path is a failure whose length counts as
``penalty_m`` (3499.99 m). Each returned path is audited by the independent shapely check and compared
with the optimum of the ``exact`` planner.

Stored in the results store as records of the study (:mod:`mrtpp.store.records`; restartable: a
finished map and planner is never rerun while its settings are unchanged):

- ``pairs`` (one per map): the pairs as a ``mrtpp-path-cases/1`` document, each case with its optimum
  length ``optimum_m``, and the hash of the settings they were drawn with; also written to
  ``<results>/paths/<env>-cases.json``, which ``mrtpp paths --cases`` reads;
- ``queries`` (one per map and planner): one value per case of ``case, time_ms, length_m, status,
  collision_free, expansions, encoder_ms`` (status ``ok``, ``failed`` or ``timeout``; ``collision_free``
  1 or 0, NaN without a path; ``expansions`` the nodes a node search expanded, NaN for planners without
  one; ``encoder_ms`` the part of ``time_ms`` a learned planner spent in its encoder), with the hash of
  the planner's settings.

From those, the report (:mod:`mrtpp.report.paths`) writes ``<results>/paths.csv`` (one row per map and
planner), ``paths.md`` (next to the paper's Fig. 3 values, with the machine and versions it ran on),
``paths.png`` (Fig. 3-style bars) and the paper comparison.

Search effort against A* (the Neural A* paper's metrics): for a planner of :data:`CELL_SEARCHES`, on the
queries both it and ``astar`` solved, ``exp_reduction_pct`` is the mean of ``max(0, 1 - expansions /
astar expansions)`` and ``no_longer_pct`` the share of paths at most :data:`LENGTH_TOLERANCE_M` longer
than A*'s (after the shared smoothing).
"""

from __future__ import annotations

import json
import os
import tomllib
import zlib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from mrtpp.core import registry
from mrtpp.harness.queries import timed_queries
from mrtpp.store.records import StudyRecords
from mrtpp.store.results import CoordinatorLock, ResultsStore
from mrtpp.core.study import check_kind
from mrtpp.core.data import SCENARIO_DIR
from mrtpp.core.digests import json_digest
from mrtpp.core.errors import InputError
from mrtpp.core.files import output_path
from mrtpp.maps import load_map, map_to_dict
from mrtpp.planning.base import declared
from mrtpp.planning.cases import CASES_FORMAT
from mrtpp.planning.check import ShapelyCollisionCheck
from mrtpp.planning.collision import CollisionModel

RECORD_KEYS = {"pairs": ("env",), "queries": ("env", "planner")}
"""The fields that identify each kind of record the study stores (:attr:`mrtpp.core.study.Study.record_keys`)."""
SUMMARY_COLUMNS = ["env", "planner", "tests", "time_ms_mean", "time_ms_median", "length_m_mean",
                   "failures", "over_optimum_pct_mean", "over_optimum_pct_max", "collisions",
                   "expansions_mean", "exp_reduction_pct", "no_longer_pct", "encoder_ms_mean"]
RAW_COLUMNS = ["case", "time_ms", "length_m", "status", "collision_free", "expansions", "encoder_ms"]
RAW_VERSION = 2
"""Version of the raw-table layout, part of every planner's settings hash (2: ``expansions`` and
``encoder_ms`` added)."""

CELL_SEARCHES = ("neural-astar",)
"""Planners whose expansions are grid cells, like A*'s, and so are compared with A*'s. (JPS expands
jump points, each standing for a scan of many cells: its count is reported, not compared.)"""

LENGTH_TOLERANCE_M = 1e-6
"""How much longer than A*'s a path may be and still count as no longer."""

Progress = Callable[[str, int, int], None]
"""``progress(label, done, total)``: label ``"<env>/<planner>"`` (or ``"<env>/pairs"``)."""

_DRAW_BATCH = 4096
_MAX_DRAW_ROUNDS = 200


@dataclass(frozen=True)
class MapEntry:
    """One map of the experiment: its table label, map spec, robot radius and planner settings."""

    env: str
    map: str
    robot_radius_m: float
    settings: dict = field(default_factory=dict)


@dataclass(frozen=True)
class PathsConfig:
    """Everything that defines the experiment (see ``mrtpp/scenarios/paths.toml``)."""

    name: str
    maps: tuple[MapEntry, ...]
    planners: tuple[str, ...] = ("ovs", "exact", "astar", "jps", "rrtstar", "neural-astar")
    tests: int = 1000
    seed: int = 0
    time_limit_ms: float = 1499.99
    penalty_m: float = 3499.99


def load_paths_config(path: str | os.PathLike = "paths",
                      map_overrides: dict[str, str] | None = None) -> PathsConfig:
    """Read a path-experiment scenario; a bare name such as ``paths`` means ``mrtpp/scenarios/paths.toml``.

    Parameters
    ----------
    path : scenario file or bare name.
    map_overrides : ``{env: map spec}`` replacing the ``map`` of those entries, e.g.
        ``{"large": "path/to/paper-large-map.json"}``.

    Raises
    ------
    InputError
        On an unreadable file, unknown keys, bad values, unknown planners or an unknown env.
    """
    path = Path(path)
    if not path.suffix and not path.is_file():
        path = SCENARIO_DIR / f"{path}.toml"
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise InputError(f"{path}: cannot read scenario ({err})") from None
    scalars = {"name": str, "tests": int, "seed": int, "time_limit_ms": float, "penalty_m": float}
    check_kind(path, data, "paths")
    unknown = sorted(set(data) - set(scalars) - {"kind", "planners", "maps"})
    if unknown:
        raise InputError(f"{path}: unknown key '{unknown[0]}'")
    values = {}
    for key, kind in scalars.items():
        if key in data:
            try:
                values[key] = kind(data[key])
            except (TypeError, ValueError):
                raise InputError(f"{path}: '{key}' must be a {kind.__name__}") from None
    if "planners" in data:
        if not isinstance(data["planners"], list) or not data["planners"]:
            raise InputError(f"{path}: 'planners' must be a non-empty list of names")
        values["planners"] = tuple(str(name) for name in data["planners"])
    maps = tuple(_map_entry(path, index, entry) for index, entry in enumerate(data.get("maps", [])))
    config = PathsConfig(name=values.pop("name", path.stem), maps=maps, **values)
    if map_overrides:
        config = with_maps(config, map_overrides)
    return _checked(config, path)


def with_maps(config: PathsConfig, map_overrides: dict[str, str]) -> PathsConfig:
    """A copy of ``config`` whose entries named in ``map_overrides`` (``{env: spec}``) use other maps."""
    envs = {entry.env for entry in config.maps}
    for env in map_overrides:
        if env not in envs:
            raise InputError(f"map override '{env}': no such env (known: {', '.join(sorted(envs))})")
    maps = tuple(replace(entry, map=str(map_overrides.get(entry.env, entry.map))) for entry in config.maps)
    return replace(config, maps=maps)


def _map_entry(path: Path, index: int, data: object) -> MapEntry:
    if not isinstance(data, dict):
        raise InputError(f"{path}: [[maps]] entry {index} must be a table")
    unknown = sorted(set(data) - {"env", "map", "robot_radius_m", "settings"})
    if unknown:
        raise InputError(f"{path}: [[maps]] entry {index}: unknown key '{unknown[0]}'")
    if "env" not in data or "map" not in data:
        raise InputError(f"{path}: [[maps]] entry {index} needs 'env' and 'map'")
    settings = data.get("settings", {})
    if not isinstance(settings, dict) or not all(isinstance(v, dict) for v in settings.values()):
        raise InputError(f"{path}: [[maps]] entry {index}: 'settings' must map planner names to tables")
    try:
        radius = float(data.get("robot_radius_m", 2.5))
    except (TypeError, ValueError):
        raise InputError(f"{path}: [[maps]] entry {index}: 'robot_radius_m' must be a number") from None
    return MapEntry(str(data["env"]), str(data["map"]), radius, {k: dict(v) for k, v in settings.items()})


def _checked(config: PathsConfig, source) -> PathsConfig:
    if not config.maps:
        raise InputError(f"{source}: needs at least one [[maps]] entry")
    envs = [entry.env for entry in config.maps]
    if len(set(envs)) != len(envs):
        raise InputError(f"{source}: env names must be unique, got {envs}")
    if config.tests < 1:
        raise InputError(f"{source}: tests must be at least 1")
    if not (config.time_limit_ms > 0 and config.penalty_m > 0):
        raise InputError(f"{source}: time_limit_ms and penalty_m must be positive")
    for name in config.planners:
        registry.path_planner(name)
    for entry in config.maps:
        if not entry.robot_radius_m > 0:
            raise InputError(f"{source}: env '{entry.env}': robot_radius_m must be positive")
        for name in entry.settings:
            if name not in config.planners:
                raise InputError(f"{source}: env '{entry.env}': settings for '{name}', not in planners")
    return config


# ----------------------------------------------------------------------------------------------------
# Running


def _digest(payload: dict) -> str:
    return json_digest(payload)


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def draw_pairs(pmap, model: CollisionModel, exact, tests: int, seed: int, env: str):
    """``tests`` seeded start/goal pairs, uniform in the free task area, that ``exact`` connects.

    Returns
    -------
    starts, goals : (tests, 2) arrays in metres; optimum : (tests,) shortest lengths in metres.
    """
    rng = np.random.default_rng([seed, zlib.crc32(env.encode())])
    xmin, ymin, xmax, ymax = pmap.task_area
    starts, goals, optimum = [], [], []
    kept = 0
    for _ in range(_MAX_DRAW_ROUNDS):
        points = rng.uniform((xmin, ymin), (xmax, ymax), size=(2 * _DRAW_BATCH, 2))
        points = points[model.points_free(points)]
        half = len(points) // 2
        s, g = points[:half], points[half:2 * half]
        lengths = exact.plan_lengths(s, g)
        ok = np.isfinite(lengths)
        starts.append(s[ok])
        goals.append(g[ok])
        optimum.append(lengths[ok])
        kept += int(ok.sum())
        if kept >= tests:
            return (np.concatenate(starts)[:tests], np.concatenate(goals)[:tests],
                    np.concatenate(optimum)[:tests])
    raise InputError(f"{pmap.source}: could not draw {tests} connected start/goal pairs in its free area")


def _cases_document(entry: MapEntry, starts, goals, optimum) -> dict:
    return {
        "format": CASES_FORMAT, "map": entry.map, "robot_radius": entry.robot_radius_m,
        "note": f"Fig. 3 path experiment, env {entry.env}: random connected pairs; optimum_m from 'exact'",
        "cases": [{"start": s.tolist(), "goal": g.tolist(), "optimum_m": float(o)}
                  for s, g, o in zip(starts, goals, optimum)],
    }


def _planner_kwargs(name: str, entry: MapEntry, config: PathsConfig) -> dict:
    cls = registry.path_planner(name)
    kwargs = {"robot_radius_m": entry.robot_radius_m, **entry.settings.get(name, {})}
    if declared(cls, "time_limited"):
        kwargs.setdefault("time_limit_ms", config.time_limit_ms)
    return kwargs


def _run_planner(name: str, kwargs: dict, pmap, starts, goals, checker, time_limit_ms: float,
                 label: str, progress: Progress | None) -> pd.DataFrame:
    """Plan every pair with one planner, each ``plan`` call timed alone (:func:`mrtpp.harness.queries.timed_queries`)."""
    planner = registry.path_planner(name)(pmap, **kwargs)
    rows = []
    for query in timed_queries(planner, starts, goals):
        path, time_ms = query.path, query.time_ms
        if time_ms > time_limit_ms:
            status = "timeout"
        else:
            status = "failed" if path is None else "ok"
        rows.append({
            "case": query.case, "time_ms": time_ms,
            "length_m": path.length_m if path is not None else np.nan, "status": status,
            "collision_free": int(checker.path_collision_free(path.points)) if path is not None else np.nan,
            "expansions": query.expansions if query.expansions is not None else np.nan,
            "encoder_ms": query.encoder_ms if query.encoder_ms is not None else np.nan,
        })
        if progress is not None:
            progress(label, query.case + 1, len(starts))
    return pd.DataFrame(rows, columns=RAW_COLUMNS)


def _pairs_hash(entry: MapEntry, pmap, config: PathsConfig, tests: int) -> str:
    return _digest({"env": entry.env, "map": map_to_dict(pmap), "radius": entry.robot_radius_m,
                    "seed": config.seed, "tests": tests})


def _planner_hash(pairs_hash: str, name: str, kwargs: dict, config: PathsConfig) -> str:
    return _digest({"pairs": pairs_hash, "planner": name, "kwargs": kwargs, "limit": config.time_limit_ms,
                    "raw": RAW_VERSION})


def _raw_table(record: dict) -> pd.DataFrame:
    return pd.DataFrame(record["columns"], columns=RAW_COLUMNS)


def _run_env(entry: MapEntry, config: PathsConfig, tests: int, records: StudyRecords, cases_dir: Path,
             progress: Progress | None) -> None:
    """Run one map: its pairs and one raw table per planner, each stored as soon as it is complete."""
    pmap = load_map(entry.map)
    pairs_hash = _pairs_hash(entry, pmap, config, tests)
    pairs = records.find(kind="pairs", env=entry.env)
    if pairs is None or pairs["pairs_hash"] != pairs_hash:
        if progress is not None:
            progress(f"{entry.env}/pairs", 0, tests)
        exact = registry.path_planner("exact")(pmap, robot_radius_m=entry.robot_radius_m)
        starts, goals, optimum = draw_pairs(pmap, exact.model, exact, tests, config.seed, entry.env)
        pairs = records.add({"kind": "pairs", "env": entry.env, "pairs_hash": pairs_hash,
                             "cases": _cases_document(entry, starts, goals, optimum)})
        if progress is not None:
            progress(f"{entry.env}/pairs", tests, tests)
    _write_atomic(output_path(cases_dir, entry.env, "-cases.json"), json.dumps(pairs["cases"]))
    cases = pairs["cases"]["cases"]
    starts = np.array([c["start"] for c in cases], dtype=np.float64)
    goals = np.array([c["goal"] for c in cases], dtype=np.float64)
    checker = ShapelyCollisionCheck(pmap, entry.robot_radius_m)
    for name in config.planners:
        kwargs = _planner_kwargs(name, entry, config)
        planner_hash = _planner_hash(pairs_hash, name, kwargs, config)
        label = f"{entry.env}/{name}"
        stored = records.find(kind="queries", env=entry.env, planner=name)
        if stored is not None and stored["planner_hash"] == planner_hash:
            if progress is not None:
                progress(label, tests, tests)
            continue
        if progress is not None:
            progress(label, 0, tests)
        table = _run_planner(name, kwargs, pmap, starts, goals, checker, config.time_limit_ms, label, progress)
        records.add({"kind": "queries", "env": entry.env, "planner": name, "planner_hash": planner_hash,
                     "columns": {column: table[column].tolist() for column in RAW_COLUMNS}})


def stored_raw(config: PathsConfig, records: StudyRecords) -> dict[str, dict[str, pd.DataFrame]]:
    """The stored raw tables of ``config``'s maps and planners (each with its pairs' ``optimum_m``), by env
    and planner; a planner whose table was made with other settings, or is missing, is left out."""
    raw = {}
    for entry in config.maps:
        pairs = records.find(kind="pairs", env=entry.env)
        if pairs is None:
            continue
        optimum = np.array([c["optimum_m"] for c in pairs["cases"]["cases"]], dtype=np.float64)
        raw[entry.env] = {}
        for name in config.planners:
            stored = records.find(kind="queries", env=entry.env, planner=name)
            expected = _planner_hash(pairs["pairs_hash"], name, _planner_kwargs(name, entry, config), config)
            if stored is not None and stored["planner_hash"] == expected:
                raw[entry.env][name] = _raw_table(stored).assign(optimum_m=optimum)
    return raw


def run_paths_experiment(config: PathsConfig, results_dir: str | os.PathLike, tests: int | None = None,
                         progress: Progress | None = None, records: StudyRecords | None = None) -> pd.DataFrame:
    """Run the Fig. 3 experiment (Section V-A): the raw results in the results store, and their summary.

    ``paths.csv``, ``paths.md``, ``paths.png`` and the paper comparison are the report's
    (:func:`mrtpp.report.paths.write_paths_report` of the returned table).

    Parameters
    ----------
    config : the experiment, e.g. ``load_paths_config("paths")``.
    results_dir : output folder: the raw tables go to its ``runs.sqlite`` (study ``paths``), each map's
        pairs also to ``<results_dir>/paths/<env>-cases.json``.
    tests : pairs per map, overriding ``config.tests``.
    progress : called as ``progress(label, done, total)`` with label ``"<env>/<planner>"`` after every
        query (``done = 0`` when a planner starts; ``done = total`` at once for a stored result), and
        ``"<env>/pairs"`` while the pairs are drawn.
    records : the study's records in an open store (:class:`PathsStudy` passes them); without, the
        store of ``results_dir`` is locked and opened here.

    Returns
    -------
    The summary table (columns :data:`SUMMARY_COLUMNS`), one row per map and planner.
    """
    tests = config.tests if tests is None else int(tests)
    if tests < 1:
        raise InputError(f"tests must be at least 1, got {tests}")
    results_dir = Path(results_dir)
    if records is None:
        with CoordinatorLock(results_dir), ResultsStore(results_dir) as store:
            return run_paths_experiment(config, results_dir, tests, progress,
                                        store.study_records("paths", RECORD_KEYS))
    cases_dir = results_dir / "paths"
    cases_dir.mkdir(parents=True, exist_ok=True)
    for entry in config.maps:
        _run_env(entry, config, tests, records, cases_dir, progress)
    return summarise_paths(stored_raw(config, records), config.penalty_m)


# ----------------------------------------------------------------------------------------------------
# Summary and report


def summarise_paths(raw: dict[str, dict[str, pd.DataFrame]], penalty_m: float) -> pd.DataFrame:
    """One row per (env, planner) from raw tables with ``optimum_m`` added.

    ``length_m_mean`` scores every failed or timed-out query as ``penalty_m``; the over-optimum
    percentages are over the successful queries with a positive optimum; ``collisions`` counts returned
    paths the shapely audit rejects; ``expansions_mean`` is over the queries whose search ran,
    ``exp_reduction_pct`` and ``no_longer_pct`` compare with ``astar`` (module docstring), and
    ``encoder_ms_mean`` is over the queries that reached the encoder.
    """
    rows = []
    for env, planners in raw.items():
        for name, table in planners.items():
            reduction, no_longer = _against_astar(table, planners.get("astar"), name)
            ok = (table["status"] == "ok").to_numpy()
            lengths = table["length_m"].to_numpy(dtype=np.float64)
            scored = np.where(ok, lengths, penalty_m)
            optimum = table["optimum_m"].to_numpy(dtype=np.float64)
            usable = ok & (optimum > 0)
            over = 100.0 * (lengths[usable] / optimum[usable] - 1.0)
            rows.append({
                "env": env, "planner": name, "tests": len(table),
                "time_ms_mean": float(table["time_ms"].mean()),
                "time_ms_median": float(table["time_ms"].median()),
                "length_m_mean": float(scored.mean()),
                "failures": int((~ok).sum()),
                "over_optimum_pct_mean": float(over.mean()) if len(over) else np.nan,
                "over_optimum_pct_max": float(over.max()) if len(over) else np.nan,
                "collisions": int((table["collision_free"] == 0).sum()),
                "expansions_mean": _finite_mean(table, "expansions"),
                "exp_reduction_pct": reduction, "no_longer_pct": no_longer,
                "encoder_ms_mean": _finite_mean(table, "encoder_ms"),
            })
    return pd.DataFrame(rows, columns=SUMMARY_COLUMNS)


def _finite_mean(table: pd.DataFrame, column: str) -> float:
    values = table[column].to_numpy(dtype=np.float64) if column in table else np.array([np.nan])
    return float(np.nanmean(values)) if np.isfinite(values).any() else np.nan


def _against_astar(table: pd.DataFrame, astar: pd.DataFrame | None, name: str) -> tuple[float, float]:
    """(mean expansion reduction %, share of paths no longer %) against ``astar``, NaN if not comparable."""
    if astar is None or name not in CELL_SEARCHES or "expansions" not in table or "expansions" not in astar:
        return np.nan, np.nan
    mine = table["expansions"].to_numpy(dtype=np.float64)
    theirs = astar["expansions"].to_numpy(dtype=np.float64)
    both = ((table["status"] == "ok") & (astar["status"] == "ok")).to_numpy()
    both = both & np.isfinite(mine) & (theirs > 0)
    if not both.any():
        return np.nan, np.nan
    reduction = np.maximum(0.0, 1.0 - mine[both] / theirs[both])
    lengths = table["length_m"].to_numpy(dtype=np.float64)[both]
    no_longer = lengths <= astar["length_m"].to_numpy(dtype=np.float64)[both] + LENGTH_TOLERANCE_M
    return 100.0 * float(reduction.mean()), 100.0 * float(no_longer.mean())
