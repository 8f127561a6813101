"""Where a Neural A* query's time goes (``mrtpp neural-astar timing``): encoder windows, search and
smoothing, and the whole-grid encoder, on the first pairs of the Fig. 3 experiment (Section V-A)."""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass

import numpy as np

from mrtpp.baselines.paths.neural_astar.encoder import CNNEncoder
from mrtpp.baselines.paths.neural_astar.planner import NeuralAStarPlanner
from mrtpp.core import registry
from mrtpp.core.errors import InputError
from mrtpp.experiments.paths import draw_pairs, load_paths_config
from mrtpp.harness.queries import timed_queries
from mrtpp.maps import load_map


@dataclass(frozen=True)
class NeuralTiming:
    """What one timing run measured (milliseconds are medians over the queries or the repeats)."""

    env: str
    cells: tuple[int, int]
    """The grid's size, ``(nx, ny)``."""
    build_s: float
    """Building the planner, which encodes the map once."""
    queries: int
    query_ms: float
    encoder_ms: float
    search_ms: float
    """Search and smoothing: the query's time less its encoder windows."""
    full_repeats: int
    full_grid_ms: float
    """One whole-grid encoding (what ``encoder=full`` pays per query)."""
    mean_length_m: float
    paths: int
    mean_expansions: float


def time_neural_astar(env: str, map_spec: str = "", queries: int = 100, full_repeats: int = 3,
                      weights: str = "authors") -> NeuralTiming:
    """Time Neural A* on the first ``queries`` pairs of the Fig. 3 experiment's map ``env`` (same seed and
    grid settings as the scenario ``paths``; ``map_spec`` replaces the map). ``InputError`` for an unknown env."""
    config = load_paths_config("paths", map_overrides={env: map_spec} if map_spec else None)
    entry = next((e for e in config.maps if e.env == env), None)
    if entry is None:
        raise InputError(f"--env: no env '{env}' in mrtpp/scenarios/paths.toml "
                         f"(known: {', '.join(e.env for e in config.maps)})")
    pmap = load_map(entry.map)
    exact = registry.path_planner("exact")(pmap, robot_radius_m=entry.robot_radius_m)
    starts, goals, _ = draw_pairs(pmap, exact.model, exact, queries, config.seed, env)
    settings = dict(entry.settings.get("neural-astar", {}), weights=weights, encoder="incremental")
    begin = time.perf_counter()
    planner = NeuralAStarPlanner(pmap, robot_radius_m=entry.robot_radius_m, **settings)
    build_s = time.perf_counter() - begin
    total, encoder, lengths, expansions = [], [], [], []
    for query in timed_queries(planner, starts, goals):
        total.append(query.time_ms)
        encoder.append(query.encoder_ms)
        lengths.append(query.path.length_m if query.path is not None else np.nan)
        expansions.append(query.expansions if query.expansions is not None else np.nan)
    x = CNNEncoder.inputs(planner.free2d, (0, 0), (planner.grid.ny - 1, planner.grid.nx - 1))
    full = []
    for _ in range(full_repeats):
        begin = time.perf_counter()
        planner.encoder.encode(x)
        full.append(1000.0 * (time.perf_counter() - begin))
    search = np.array(total) - np.array(encoder)
    return NeuralTiming(env, (planner.grid.nx, planner.grid.ny), build_s, queries, statistics.median(total),
                        statistics.median(encoder), float(np.median(search)), full_repeats,
                        statistics.median(full), float(np.nanmean(lengths)), int(np.isfinite(lengths).sum()),
                        float(np.nanmean(expansions)))
