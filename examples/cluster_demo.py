"""docs/cluster.md's recipe on one machine: a Dask cluster, a plug-in solver, local and cluster rows in one grid.

A :class:`distributed.LocalCluster` with two worker processes of one thread each stands in for
``dask scheduler`` and ``dask worker tcp://HOST:8786 --nworkers 2 --nthreads 1``. Run from the checkout
(needs ``pip install -e '.[cluster]'``)::

    .venv/bin/python examples/cluster_demo.py --results /tmp/cluster-demo

1. The environment every worker needs (the plug-in solver's registration and module path) is set
   before the workers start, since each worker reads it when it starts.
2. ``mrtpp bench T10R2 --trials 1 --scheduler ADDRESS``: trial 0 is solved on the cluster's workers
   (and its cost matrices built there).
3. ``mrtpp bench T10R2 --trials 2`` on this machine, into the same results folder: trial 0 is stored
   already, so only trial 1 runs; the grid's tables cover both.
4. The store's rows, one line each: a cluster row has no ``concurrent_solves`` (NULL); a local row
   says how many solves ran at once on this machine (1).
"""

from __future__ import annotations

import argparse
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parent
PLUGIN = "mine=my_solver:InsertionSolver"


def bench(results: Path, *options: str) -> None:
    """``mrtpp bench T10R2`` with this demo's solvers and results folder, plus ``options``."""
    command = [sys.executable, "-m", "mrtpp", "bench", "T10R2", "--solvers", "mine,auction",
               "--results", str(results), *options]
    subprocess.run(command, check=True)


def stored_rows(results: Path) -> list[tuple]:
    """``(trial, solver, status, concurrent_solves, machine node)`` of every stored run."""
    with sqlite3.connect(results / "runs.sqlite") as db:
        return db.execute("SELECT trial, solver, status, concurrent_solves, json_extract(machine, '$.node') "
                          "FROM runs ORDER BY trial, solver").fetchall()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, required=True, help="results folder (store, tables, cache)")
    results = parser.parse_args().results

    from distributed import LocalCluster

    os.environ["MRTPP_SOLVERS"] = PLUGIN
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(EXAMPLES), os.environ.get("PYTHONPATH")]))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        bench(results, "--trials", "1", "--scheduler", cluster.scheduler_address)
    bench(results, "--trials", "2")
    print("trial solver status concurrent_solves node")
    for row in stored_rows(results):
        print(*("NULL" if value is None else value for value in row))


if __name__ == "__main__":
    main()
