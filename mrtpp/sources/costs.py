"""Cost matrices of collision-free path lengths, built once per instance (Section IV-B, Eqs. 8-9).

``C_rt[i, j]`` is the path length from robot ``i``'s depot to task ``j``, ``C_t[j, k]`` from task ``j`` to
task ``k`` and ``C_tr[j, i]`` from task ``j`` back to depot ``i``, all in metres. As in the paper, OVS
plans every ordered pair separately (its paths are not symmetric). A planner with a batch all-pairs form
(``length_matrix``, e.g. the exact visibility graph) is called once; one with a pairwise batch form
(``plan_lengths``, e.g. OVS) is called per source with that source's targets; any other planner is
called pair by pair. The work is cut into blocks of consecutive source points (:func:`source_blocks`),
computed here, in forked worker processes or on a Dask cluster (``scheduler``), and every block's rows
are copied straight into the three matrices: the builder never holds a list of pairs or more than a
few blocks beside the result (``8 (T^2 + 2 R T)`` bytes). A batch planner runs as one block here, on
``workers`` threads of this process when its ``length_matrix`` takes a ``threads`` argument (the exact
planner then tests each straight segment once for both directions, half the segment tests of a build
by blocks, and holds one all-points square while it runs), and by blocks on a cluster, one thread per
block, each worker holding only its block, the planner and the points; the threads end with the call,
and forked worker processes serve only planners without a batch form, so the two never share cores.
A block's rows do not depend on how the sources were cut nor on the thread count, so every way gives
the same matrices to the bit. Results are cached under ``cache_dir`` keyed by a hash of the map
geometry, the planner, its parameters and the points: one uncompressed ``.npz`` of the three float64
matrices and the build time.

Measured for the exact planner at T5000R500 on the built-in large map (5,500 points, 30 M pairs) on a
2-core Xeon shared with other jobs (load average 2 to 5): about 4 s of CPU time per build; 3.5 to 6 s
wall with ``workers=2`` (Linux's fair share per session left the build about one core), about
2.5 s estimated for two idle cores from the threads' CPU times, of which about 0.8 s are the serial
copies into the three matrices; peak resident memory about 630 MB, the three matrices (224 MB) and the
all-points square (242 MB) included.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from mrtpp.core import registry
from mrtpp.core.errors import InputError
from mrtpp.maps import PolygonMap, map_to_dict
from mrtpp.planning.base import declared
from mrtpp.sources.scenario import Instance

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


def n_ordered_pairs(n_robots: int, n_tasks: int, plan_returns: bool = True) -> int:
    """How many pairs :func:`ordered_pairs` lists, without listing them."""
    return n_robots * n_tasks * (2 if plan_returns else 1) + n_tasks * (n_tasks - 1)


def source_blocks(n_points: int, workers: int) -> list[tuple[int, int]]:
    """Consecutive ranges ``[a, b)`` of source points, the unit of work of one worker task.

    About 16 blocks per worker (for load balance and progress), at most 64 sources each, so a block's
    rows (``b - a`` by ``n_points``) stay small beside the matrices at every size.
    """
    rows = max(1, min(64, -(-n_points // (max(workers, 1) * 16))))
    return [(a, min(a + rows, n_points)) for a in range(0, n_points, rows)]


def _block_targets(source: int, n_robots: int, n_points: int, plan_returns: bool) -> np.ndarray:
    """Target points of one source: every task from a depot; the other tasks (and the depots) from a task."""
    if source < n_robots:
        return np.arange(n_robots, n_points)
    tasks = np.r_[np.arange(n_robots, source), np.arange(source + 1, n_points)]
    return np.r_[np.arange(n_robots), tasks] if plan_returns else tasks


@dataclass
class MatrixWork:
    """What a worker needs to compute blocks of rows: the planner, the points and the pair rule.

    ``target_legs`` is the planner's ``node_legs(points)`` for a batch planner that offers it and runs
    by blocks (computed once per build and reused by every block). ``threads`` is what a batch planner
    whose ``length_matrix`` takes a ``threads`` argument may use for one call: every core of the build
    when it runs as one block here, one per block on a cluster.
    """

    planner: object
    points: np.ndarray
    n_robots: int
    plan_returns: bool
    target_legs: np.ndarray | None = None
    threads: int = 1

    @classmethod
    def prepare(cls, planner, points: np.ndarray, n_robots: int, plan_returns: bool, blocks: bool,
                threads: int = 1) -> "MatrixWork":
        """The work of one build; ``blocks``: a batch planner will run by blocks (compute its target legs,
        one thread per block); else it runs as one block on ``threads`` threads."""
        batch = blocks and declared(planner, "length_matrix") is not None and declared(planner, "node_legs") is not None
        return cls(planner, points, n_robots, plan_returns, planner.node_legs(points) if batch else None,
                   1 if blocks else max(1, threads))

    def pairs_in(self, a: int, b: int) -> int:
        """Needed pairs whose source lies in ``[a, b)``."""
        n_tasks = len(self.points) - self.n_robots
        robots = max(0, min(b, self.n_robots) - a)
        per_task = n_tasks - 1 + (self.n_robots if self.plan_returns else 0)
        return robots * n_tasks + (b - a - robots) * per_task

    def rows(self, a: int, b: int) -> np.ndarray:
        """(b - a, n_points) lengths in metres from sources ``a..b-1`` to every point.

        Only the needed entries are meaningful (NaN where the planner found no path); the others
        (depot to depot, a point to itself, unplanned return legs) may hold anything.
        """
        planner, points = self.planner, self.points
        batch = declared(planner, "length_matrix")
        if batch is not None:
            extra = {} if self.target_legs is None else {"target_legs": self.target_legs}
            if self.threads > 1 and _takes_threads(batch):
                extra["threads"] = self.threads
            return np.asarray(batch(points[a:b], points, **extra), dtype=np.float64)
        targets = [_block_targets(source, self.n_robots, len(points), self.plan_returns) for source in range(a, b)]
        rows = np.repeat(np.arange(b - a), [len(t) for t in targets])
        columns = np.concatenate(targets)
        out = np.zeros((b - a, len(points)))
        out[rows, columns] = _pair_lengths(planner, points[a + rows], points[columns])
        return out


def _takes_threads(method) -> bool:
    """Does a batch ``length_matrix`` take a ``threads`` argument (an optional extension of the contract)?"""
    try:
        return "threads" in inspect.signature(method).parameters
    except (TypeError, ValueError):
        return False


def _pair_lengths(planner, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    if declared(planner, "plan_lengths") is not None:
        return np.asarray(planner.plan_lengths(starts, goals), dtype=np.float64)
    out = np.full(len(starts), np.nan)
    for k, (start, goal) in enumerate(zip(starts, goals)):
        path = planner.plan(start, goal)
        if path is not None:
            out[k] = path.length_m
    return out


class _Matrices:
    """The three matrices being filled block by block: rows go straight to their place, no N x N copy."""

    def __init__(self, n_robots: int, n_tasks: int, plan_returns: bool) -> None:
        self.n_robots, self.plan_returns = n_robots, plan_returns
        self.C_rt = np.zeros((n_robots, n_tasks))
        self.C_t = np.zeros((n_tasks, n_tasks))
        self.C_tr = np.zeros((n_tasks, n_robots))

    def put(self, a: int, b: int, rows: np.ndarray) -> None:
        R = self.n_robots
        for source in range(a, b):
            row = rows[source - a]
            if source < R:
                self.C_rt[source] = row[R:]
            else:
                j = source - R
                self.C_t[j] = row[R:]
                self.C_t[j, j] = 0.0
                if self.plan_returns:
                    self.C_tr[j] = row[:R]

    def finish(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if not self.plan_returns:
            self.C_tr = np.ascontiguousarray(self.C_rt.T)
        return self.C_rt, self.C_t, self.C_tr


_WORKER_WORK: MatrixWork | None = None


def _fork_rows(a: int, b: int) -> np.ndarray:
    return _WORKER_WORK.rows(a, b)


def _fill(work: MatrixWork, matrices: _Matrices, workers: int, scheduler: str | None, progress) -> None:
    """Compute every block, here (``workers`` forked processes) or on a Dask cluster, into ``matrices``."""
    global _WORKER_WORK
    total = n_ordered_pairs(work.n_robots, len(work.points) - work.n_robots, work.plan_returns)
    done = 0

    def finished(a: int, b: int, rows: np.ndarray) -> None:
        nonlocal done
        matrices.put(a, b, rows)
        done += work.pairs_in(a, b)
        if progress:
            progress(done, total)

    if scheduler is not None:
        _fill_on_cluster(scheduler, work, finished)
    elif declared(work.planner, "length_matrix") is not None:
        finished(0, len(work.points), work.rows(0, len(work.points)))
    elif workers <= 1:
        for a, b in source_blocks(len(work.points), 1):
            finished(a, b, work.rows(a, b))
    else:
        _WORKER_WORK = work
        try:
            context = multiprocessing.get_context("fork")
            with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
                futures = {pool.submit(_fork_rows, a, b): (a, b) for a, b in source_blocks(len(work.points), workers)}
                for future in as_completed(futures):
                    finished(*futures.pop(future), future.result())
        finally:
            _WORKER_WORK = None


def _cluster_rows(work: MatrixWork, a: int, b: int) -> np.ndarray:
    """Runs on a Dask worker: the rows of one block."""
    return work.rows(a, b)


def _fill_on_cluster(scheduler: str, work: MatrixWork, finished: Callable[[int, int, np.ndarray], None]) -> None:
    """Blocks of sources as Dask tasks: each worker holds the planner and points once, and its block.

    ``work`` is sent to every worker once (``scatter(broadcast=True)``); at most two blocks per worker
    thread are in flight, so no worker accumulates finished rows the coordinator has not taken yet.
    """
    try:
        from distributed import Client, as_completed as completed
    except ImportError:
        raise InputError("--scheduler needs the optional extra: pip install 'mrtpp[cluster]'") from None
    try:
        client = Client(scheduler, timeout=SCHEDULER_TIMEOUT)
    except (OSError, TimeoutError) as err:
        raise InputError(f"--scheduler {scheduler}: cannot connect ({err})") from None
    try:
        threads = max(1, sum(client.nthreads().values()))
        shared = client.scatter(work, broadcast=True)
        blocks = iter(source_blocks(len(work.points), threads))
        spans = {}

        def submit(queue) -> None:
            block = next(blocks, None)
            if block is not None:
                future = client.submit(_cluster_rows, shared, *block, pure=False)
                spans[future.key] = block
                queue.add(future)

        queue = completed()
        for _ in range(2 * threads):
            submit(queue)
        for future in queue:
            finished(*spans.pop(future.key), future.result())
            future.release()
            submit(queue)
    finally:
        client.close()


SCHEDULER_TIMEOUT = "10s"
"""How long connecting to a Dask scheduler may take before it is reported unreachable."""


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
    scheduler: str | None = None,
    reuse_cache: bool = True,
) -> CostMatrices:
    """Build (or load from the cache) the three cost matrices of ``instance`` with ``planner``.

    Parameters
    ----------
    return_legs
        ``"planned"``: task-to-depot paths are planned like every other pair; ``"reversed"``: the
        released implementation's shortcut, ``C_tr[j, i] = C_rt[i, j]`` (with OVS the two differ, by up
        to 260 m on the paper's example instance; docs/reference-mode.md, 'Cost matrices: return legs').
    workers
        Local cores: threads of the one call of a batch planner that takes a ``threads`` argument
        (the exact planner), else worker processes; default: every CPU core.
    cache_dir
        Folder of ``<hash>.npz`` files; ``None`` disables the cache.
    progress
        Called as ``progress(done_pairs, total_pairs)`` while building.
    scheduler
        Address of a Dask scheduler (``tcp://host:8786``): the blocks of rows are computed on its
        workers instead of local processes; the matrices are the same to the bit.
    reuse_cache
        ``False``: build even when the cache has the matrices (to time the build), then store them.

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
    plan_returns = return_legs == "planned"
    n_pairs = n_ordered_pairs(n_robots, n_tasks, plan_returns)
    key = cache_key(pmap, planner, {**planner_obj.params, "return_legs": return_legs}, points)
    cache_file = Path(cache_dir) / f"{key}.npz" if cache_dir is not None else None
    if reuse_cache and cache_file is not None and cache_file.exists():
        with np.load(cache_file) as stored:
            if progress:
                progress(n_pairs, n_pairs)
            return CostMatrices(stored["C_rt"], stored["C_t"], stored["C_tr"], planner,
                                float(stored["build_time_s"]), n_pairs, True)

    workers = (os.cpu_count() or 1) if workers is None else workers
    start = time.perf_counter()
    work = MatrixWork.prepare(planner_obj, points, n_robots, plan_returns, blocks=scheduler is not None,
                              threads=workers)
    matrices = _Matrices(n_robots, n_tasks, plan_returns)
    _fill(work, matrices, workers, scheduler, progress)
    C_rt, C_t, C_tr = matrices.finish()
    build_time_s = time.perf_counter() - start
    _raise_on_unreachable(C_rt, C_t, C_tr, n_robots, points, planner, instance)
    if cache_file is not None:
        cache_file.parent.mkdir(parents=True, exist_ok=True)
        partial = cache_file.with_suffix(".tmp.npz")
        np.savez(partial, C_rt=C_rt, C_t=C_t, C_tr=C_tr, build_time_s=build_time_s)
        partial.replace(cache_file)
    return CostMatrices(C_rt, C_t, C_tr, planner, build_time_s, n_pairs, False)


def _point_name(index: int, n_robots: int, points: np.ndarray) -> str:
    kind, number = ("robot", index) if index < n_robots else ("task", index - n_robots)
    x, y = points[index]
    return f"{kind} {number} ({x:.2f}, {y:.2f})"


def _raise_on_unreachable(C_rt, C_t, C_tr, n_robots, points, planner, instance) -> None:
    """One line naming the first pair without a path (robot-task, task-task, task-robot order)."""
    bad = [np.argwhere(~np.isfinite(C_rt)), np.argwhere(~np.isfinite(C_t)), np.argwhere(~np.isfinite(C_tr))]
    count = sum(len(found) for found in bad)
    if count == 0:
        return
    offsets = [(0, n_robots), (n_robots, n_robots), (n_robots, 0)]
    kind = next(k for k, found in enumerate(bad) if len(found))
    row, column = bad[kind][0]
    source, target = row + offsets[kind][0], column + offsets[kind][1]
    raise InputError(
        f"{instance.name} on {instance.map_name}: planner '{planner}' found no path from "
        f"{_point_name(source, n_robots, points)} to {_point_name(target, n_robots, points)}"
        f" ({count} unreachable pairs in all)"
    )
