"""Make ``cases.json`` once with the auction loop as it was before its incremental bookkeeping.

For ``tests/methods/test_auction_bids.py``. Run from the repository root with the module of the revision
that still visited every robot each round (commit 1c3beb9) extracted beside the package::

    git show 1c3beb9:mrtpp/methods/auction.py > /tmp/auction_before.py
    python tests/data/auction-incremental/make_cases.py /tmp/auction_before.py

Each case is a small seeded problem (up to 8 robots and 60 tasks) whose matrices are Euclidean,
random and asymmetric (no triangle inequality), or whole multiples of 250 m (many equal bids), with
capacities that bind (exactly as many slots as tasks, or the fewest that fit) or not, and distance
limits that bind in default mode, in reference mode (below 1000 m) or not at all. Stored with it: the
routes (and ``info``) that ``run_auction`` of that module returns for the auction's and LRCA's bid
rules in both compat modes, or the error it raises.
"""

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np

from mrtpp.baselines.tasks.lrca import reference_route_marginal_gain, route_marginal_gain
from mrtpp.core.problem import Problem

N_CASES = 160
KINDS = ("euclidean", "random", "multiples", "shared-depots")
CAPACITIES = ("exact", "fewest", "loose")
LIMITS = ("none", "default", "reference")


def case_problem(seed: int) -> tuple[dict, Problem]:
    """The problem of case ``seed`` and its JSON form (all lengths in metres, rounded to the centimetre)."""
    rng = np.random.default_rng(seed)
    kind, capacity_kind, limit_kind = KINDS[seed % 4], CAPACITIES[seed // 4 % 3], LIMITS[seed // 12 % 3]
    n_robots = int(rng.integers(1, 9))
    n_tasks = int(rng.integers(1, 61 if seed % 5 == 0 else 31))
    robots = rng.uniform(0.0, 1000.0, (n_robots, 2)).round(2)
    tasks = rng.uniform(0.0, 1000.0, (n_tasks, 2)).round(2)
    if kind == "shared-depots":  # robots on two depots: their bids tie
        robots = robots[rng.integers(0, min(2, n_robots), n_robots)]
    if kind == "multiples":
        robots, tasks = (rng.integers(0, 5, (n, 2)) * 250.0 for n in (n_robots, n_tasks))
        C_rt, C_t, C_tr = (rng.integers(1, 5, shape) * 250.0 for shape in
                           ((n_robots, n_tasks), (n_tasks, n_tasks), (n_tasks, n_robots)))
    elif kind == "random":
        C_rt, C_t, C_tr = (rng.uniform(0.0, 2000.0, shape).round(2) for shape in
                           ((n_robots, n_tasks), (n_tasks, n_tasks), (n_tasks, n_robots)))
    else:
        C_rt = np.hypot(*(robots[:, None] - tasks[None]).transpose(2, 0, 1)).round(2)
        C_t = np.hypot(*(tasks[:, None] - tasks[None]).transpose(2, 0, 1)).round(2)
        C_tr = C_rt.T.copy()
    if capacity_kind == "exact":
        max_tasks = np.ones(n_robots, dtype=int)
        for _ in range(max(0, n_tasks - n_robots)):
            max_tasks[rng.integers(0, n_robots)] += 1
    elif capacity_kind == "fewest":
        max_tasks = np.full(n_robots, -(-n_tasks // n_robots))
    else:
        max_tasks = np.full(n_robots, n_tasks)
    unit = 1000.0 if seed % 2 else 100.0
    max_distance = {"none": None, "default": float(rng.uniform(1500.0, 4000.0)),
                    "reference": float(rng.uniform(300.0, 999.0))}[limit_kind]
    data = {"seed": seed, "kind": kind, "robots": robots.tolist(), "tasks": tasks.tolist(), "C_rt": C_rt.tolist(),
            "C_t": C_t.tolist(), "C_tr": C_tr.tolist(), "max_tasks": max_tasks.tolist(), "max_distance": max_distance,
            "discount": 0.95, "distance_unit": unit}
    return data, problem_of(data)


def problem_of(data: dict) -> Problem:
    """The :class:`Problem` of a stored case."""
    return Problem.from_matrices(f"case-{data['seed']}", data["robots"], data["tasks"], data["C_rt"], data["C_t"],
                                 data["C_tr"], max_tasks=data["max_tasks"], max_distance=data["max_distance"],
                                 discount=data["discount"], distance_unit=data["distance_unit"])


def outcome(before, problem: Problem, solver: str, compat: str) -> dict:
    rules = {"auction": (before.memory_aware_bid, before.reference_memory_aware_bid),
             "lrca": (route_marginal_gain, reference_route_marginal_gain)}[solver]
    try:
        solution = before.run_auction(problem, *rules, compat)
    except RuntimeError as error:
        return {"error": str(error)}
    return {"routes": solution.routes, "info": solution.info}


def main(before_path: str) -> None:
    spec = importlib.util.spec_from_file_location("auction_before", before_path)
    before = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = before  # numba resolves the kernels' globals through it
    spec.loader.exec_module(before)
    lines = []
    for seed in range(N_CASES):
        data, problem = case_problem(seed)
        data["expected"] = {f"{solver}/{compat}": outcome(before, problem, solver, compat)
                            for solver in ("auction", "lrca") for compat in ("default", "reference")}
        lines.append(json.dumps(data, separators=(",", ":")))
    out = Path(__file__).with_name("cases.json")
    out.write_text("[\n" + ",\n".join(lines) + "\n]\n")
    print(f"{out}: {N_CASES} cases")


if __name__ == "__main__":
    main(sys.argv[1])
