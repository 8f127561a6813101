"""Cost matrices of collision-free path lengths, built once per instance (Section IV-B, Eqs. 8-9).

``C_rt[i, j]`` is the path length from robot ``i``'s depot to task ``j``, ``C_t[j, k]`` from task ``j`` to
task ``k`` and ``C_tr[j, i]`` from task ``j`` back to depot ``i``, all in metres. As in the paper, OVS
plans every ordered pair separately (its paths are not symmetric). A planner with a batch all-pairs form
(``length_matrix``, e.g. the exact visibility graph) is called once; one with a pairwise batch form
(``plan_lengths``, e.g. OVS) is fed chunks of pairs in worker processes; any other planner is called
pair by pair. Results are cached under ``cache_dir`` keyed by a hash of the map geometry, the planner,
its parameters and the points.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from mrtpp import registry
from mrtpp.errors import InputError
from mrtpp.maps import PolygonMap, map_to_dict
from mrtpp.scenario import Instance

CACHE_VERSION = 1
Progress = Callable[[int, int], None]  # (pairs done so far, pairs in total)


@dataclass(frozen=True)
class CostMatrices:
    """Robot-to-task, task-to-task and task-to-robot path lengths in metres."""

    C_rt: np.ndarray
    C_t: np.ndarray
    C_tr: np.ndarray
    planner: str
    build_time_s: float
    n_pairs: int
    cached: bool


def cache_key(pmap: PolygonMap, planner: str, params: dict, points: np.ndarray) -> str:
    """Content hash of everything that determines the matrices."""
    geometry = map_to_dict(pmap)
    geometry.pop("name", None)
    blob = json.dumps(
        {"v": CACHE_VERSION, "map": geometry, "planner": planner, "params": params},
        sort_keys=True, default=float,
    ).encode()
    digest = hashlib.sha256(blob)
    digest.update(np.ascontiguousarray(points, dtype=np.float64).tobytes())
    return digest.hexdigest()[:32]


def ordered_pairs(n_robots: int, n_tasks: int, plan_returns: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Every (source, target) index pair the matrices need, indices into ``Instance.points``.

    Robots are points ``0..R-1`` and tasks ``R..R+T-1``: robot-to-task, task-to-task (both directions,
    no diagonal) and, with ``plan_returns``, task-to-robot.
    """
    robots = np.arange(n_robots)
    tasks = np.arange(n_robots, n_robots + n_tasks)
    rt = np.array(np.meshgrid(robots, tasks, indexing="ij")).reshape(2, -1)
    tt = np.array(np.meshgrid(tasks, tasks, indexing="ij")).reshape(2, -1)
    tt = tt[:, tt[0] != tt[1]]
    tr = np.array(np.meshgrid(tasks, robots, indexing="ij")).reshape(2, -1)
    pairs = np.hstack([rt, tt, tr] if plan_returns else [rt, tt])
    return pairs[0], pairs[1]


_WORKER_PLANNER = None
_WORKER_POINTS = None


def _plan_chunk(sources: np.ndarray, targets: np.ndarray) -> np.ndarray:
    return _pair_lengths(_WORKER_PLANNER, _WORKER_POINTS[sources], _WORKER_POINTS[targets])


def _pair_lengths(planner, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    if hasattr(planner, "plan_lengths"):
        return np.asarray(planner.plan_lengths(starts, goals), dtype=np.float64)
    out = np.full(len(starts), np.nan)
    for k, (start, goal) in enumerate(zip(starts, goals)):
        path = planner.plan(start, goal)
        if path is not None:
            out[k] = path.length_m
    return out


def _all_pair_lengths(planner, points, sources, targets, workers, progress) -> np.ndarray:
    global _WORKER_PLANNER, _WORKER_POINTS
    total = len(sources)
    if hasattr(planner, "length_matrix"):
        full = np.asarray(planner.length_matrix(points, points), dtype=np.float64)
        if progress:
            progress(total, total)
        return full[sources, targets]
    chunk = max(64, min(2000, total // (max(workers, 1) * 20) + 1))
    bounds = list(range(0, total, chunk)) + [total]
    lengths = np.empty(total)
    done = 0
    if workers <= 1:
        for a, b in zip(bounds[:-1], bounds[1:]):
            lengths[a:b] = _pair_lengths(planner, points[sources[a:b]], points[targets[a:b]])
            done += b - a
            if progress:
                progress(done, total)
        return lengths
    _WORKER_PLANNER, _WORKER_POINTS = planner, points
    try:
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures = {
                pool.submit(_plan_chunk, sources[a:b], targets[a:b]): (a, b)
                for a, b in zip(bounds[:-1], bounds[1:])
            }
            for future in as_completed(futures):
                a, b = futures[future]
                lengths[a:b] = future.result()
                done += b - a
                if progress:
                    progress(done, total)
    finally:
        _WORKER_PLANNER = _WORKER_POINTS = None
    return lengths


def build_cost_matrices(
    pmap: PolygonMap,
    instance: Instance,
    planner: str = "ovs",
    *,
    robot_radius_m: float = 2.5,
    planner_params: dict | None = None,
    return_legs: str = "planned",
    workers: int | None = None,
    cache_dir: str | Path | None = Path("results/cache"),
    progress: Progress | None = None,
) -> CostMatrices:
    """Build (or load from the cache) the three cost matrices of ``instance`` with ``planner``.

    Parameters
    ----------
    return_legs
        ``"planned"``: task-to-depot paths are planned like every other pair; ``"reversed"``: the
        released implementation's shortcut, ``C_tr[j, i] = C_rt[i, j]`` (with OVS the two differ, by up
        to 260 m on the paper's example instance).
    workers
        Worker processes for pairwise planners; default: every CPU core.
    cache_dir
        Folder of ``<hash>.npz`` files; ``None`` disables the cache.
    progress
        Called as ``progress(done_pairs, total_pairs)`` while building.

    Raises
    ------
    InputError
        When the planner finds no path for some pair (named by its points); costs are never infinite.
    """
    planner_obj = registry.path_planner(planner)(pmap, robot_radius_m=robot_radius_m, **(planner_params or {}))
    points = instance.points
    n_robots, n_tasks = len(instance.robots), len(instance.tasks)
    if return_legs not in ("planned", "reversed"):
        raise InputError(f"return legs '{return_legs}': expected 'planned' or 'reversed'")
    sources, targets = ordered_pairs(n_robots, n_tasks, plan_returns=return_legs == "planned")
    key = cache_key(pmap, planner, {**planner_obj.params, "return_legs": return_legs}, points)
    cache_file = Path(cache_dir) / f"{key}.npz" if cache_dir is not None else None
    if cache_file is not None and cache_file.exists():
        with np.load(cache_file) as stored:
            if progress:
                progress(len(sources), len(sources))
            return CostMatrices(stored["C_rt"], stored["C_t"], stored["C_tr"], planner,
                                float(stored["build_time_s"]), len(sources), True)

    workers = (os.cpu_count() or 1) if workers is None else workers
    start = time.perf_counter()
    lengths = _all_pair_lengths(planner_obj, points, sources, targets, workers, progress)
    build_time_s = time.perf_counter() - start
    _raise_on_unreachable(lengths, sources, targets, n_robots, points, planner, instance)

    full = np.zeros((len(points), len(points)))
    full[sources, targets] = lengths
    C_rt = full[:n_robots, n_robots:].copy()
    C_t = full[n_robots:, n_robots:].copy()
    C_tr = full[n_robots:, :n_robots].copy() if return_legs == "planned" else C_rt.T.copy()
    if cache_file is not None:
        cache_file.parent.mkdir(parents=True, exist_ok=True)
        partial = cache_file.with_suffix(".tmp.npz")
        np.savez(partial, C_rt=C_rt, C_t=C_t, C_tr=C_tr, build_time_s=build_time_s)
        partial.replace(cache_file)
    return CostMatrices(C_rt, C_t, C_tr, planner, build_time_s, len(sources), False)


def _point_name(index: int, n_robots: int, points: np.ndarray) -> str:
    kind, number = ("robot", index) if index < n_robots else ("task", index - n_robots)
    x, y = points[index]
    return f"{kind} {number} ({x:.2f}, {y:.2f})"


def _raise_on_unreachable(lengths, sources, targets, n_robots, points, planner, instance) -> None:
    bad = np.flatnonzero(~np.isfinite(lengths))
    if len(bad) == 0:
        return
    first = bad[0]
    raise InputError(
        f"{instance.name} on {instance.map_name}: planner '{planner}' found no path from "
        f"{_point_name(sources[first], n_robots, points)} to {_point_name(targets[first], n_robots, points)}"
        f" ({len(bad)} unreachable pairs in all)"
    )
