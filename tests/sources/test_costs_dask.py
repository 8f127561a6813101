"""Cost matrices on a Dask cluster: the same matrices to the bit as a local build, blocks of bounded size."""

import numpy as np
import pytest

from mrtpp.core import registry
from mrtpp.sources.costs import build_cost_matrices, n_ordered_pairs, ordered_pairs, source_blocks
from mrtpp.core.errors import InputError
from mrtpp.maps import load_map
from mrtpp.planning.base import declared
from mrtpp.sources.scenario import draw_instance

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def large():
    return load_map("large")


@pytest.fixture(scope="module")
def instance(large):
    return draw_instance(large, "T40R6", seed=5)


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as local:
        yield local


BATCH_PLANNERS = [name for name in sorted(registry.PATH_PLANNERS)
                  if declared(registry.path_planner(name), "plan_lengths") is not None]
"""The planners with a batch form (OVS, the exact planner): the ones fast enough to build matrices here."""


@pytest.mark.parametrize("planner", BATCH_PLANNERS)
def test_cluster_build_equals_local_build_bit_for_bit(large, instance, cluster, planner):
    local = build_cost_matrices(large, instance, planner, workers=1, cache_dir=None)
    seen = []
    remote = build_cost_matrices(large, instance, planner, cache_dir=None, scheduler=cluster.scheduler_address,
                                 progress=lambda done, total: seen.append((done, total)))
    for name in ("C_rt", "C_t", "C_tr"):
        assert np.array_equal(getattr(local, name), getattr(remote, name)), name
    assert seen[-1] == (local.n_pairs, local.n_pairs)
    assert all(a[0] < b[0] for a, b in zip(seen, seen[1:]))


def test_cluster_build_with_reversed_returns(large, instance, cluster):
    local = build_cost_matrices(large, instance, "ovs", workers=2, return_legs="reversed", cache_dir=None)
    remote = build_cost_matrices(large, instance, "ovs", return_legs="reversed", cache_dir=None,
                                 scheduler=cluster.scheduler_address)
    assert np.array_equal(local.C_tr, remote.C_tr) and np.array_equal(local.C_tr, local.C_rt.T)


def test_unreachable_scheduler_is_one_line_of_input_error(large, instance, monkeypatch):
    monkeypatch.setattr("mrtpp.sources.costs.SCHEDULER_TIMEOUT", "1s")
    with pytest.raises(InputError, match="--scheduler tcp://127.0.0.1:9: cannot connect"):
        build_cost_matrices(large, instance, "ovs", cache_dir=None, scheduler="tcp://127.0.0.1:9")


def test_blocks_cover_every_source_once_and_stay_small():
    for n_points, workers in ((7, 1), (550, 2), (5500, 2), (5500, 64)):
        blocks = source_blocks(n_points, workers)
        assert blocks[0][0] == 0 and blocks[-1][1] == n_points
        assert all(a1 == b0 for (_, b0), (a1, _) in zip(blocks, blocks[1:]))
        assert max(b - a for a, b in blocks) <= 64


def test_pair_count_without_listing_pairs():
    for robots, tasks, returns in ((3, 4, True), (5, 9, False), (1, 1, True)):
        assert n_ordered_pairs(robots, tasks, returns) == len(ordered_pairs(robots, tasks, returns)[0])


def test_bench_jobs_built_on_the_cluster_equal_local_ones(cluster):
    from dataclasses import replace

    from mrtpp.harness.config import Group, SolverEntry, load_config
    from mrtpp.harness.executors import DaskExecutor, LocalExecutor
    from mrtpp.experiments.grid import pending_jobs

    config = replace(load_config("bench"), groups=(Group.of("", instances=["T20R3"]),), trials=1,
                     solvers=(SolverEntry("auction", "auction"),))
    executor = DaskExecutor(cluster.scheduler_address)
    try:
        assert executor.scheduler == cluster.scheduler_address and LocalExecutor(1).scheduler is None
        [remote] = pending_jobs(config, set(), cache_dir=None, workers=1, scheduler=executor.scheduler)
    finally:
        executor.close()
    [local] = pending_jobs(config, set(), cache_dir=None, workers=1)
    assert remote.problem_hash == local.problem_hash
    assert np.array_equal(remote.problem.C_t, local.problem.C_t)
