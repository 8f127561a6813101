"""Auction cases the auction's tests share: the released implementation's fixtures and random problems."""

import json

import numpy as np
from hypothesis import strategies as st

from mrtpp.core.problem import Problem, load_problem, validate


FIXTURES = ["T30R5-s2-exact", "paper-example-T100R10-ovs", "T200R20-s1-exact", "T500R50-s1-exact"]


def fixture(auction_fixture, name):
    path = auction_fixture(name)
    return load_problem(path), json.loads(path.read_text())["expected"]["reference"]


def assignment_violations(problem, solution):
    """Violations other than the soft distance limit: missing, repeated or unknown tasks, capacity."""
    return [v for v in validate(problem, solution) if "over max_distance" not in v]


def random_problem(seed, n_robots, n_tasks, capacity, limit_m, euclidean=True) -> Problem:
    """Depots on the right, tasks in a square; Euclidean matrices, or random asymmetric ones."""
    rng = np.random.default_rng(seed)
    robots = np.column_stack([np.full(n_robots, 1100.0), rng.uniform(0.0, 1000.0, n_robots)])
    tasks = rng.uniform(0.0, 1000.0, (n_tasks, 2))
    if euclidean:
        C_rt = np.hypot(*(robots[:, None] - tasks[None]).transpose(2, 0, 1))
        C_t = np.hypot(*(tasks[:, None] - tasks[None]).transpose(2, 0, 1))
        C_tr = C_rt.T
    else:
        C_rt = rng.uniform(0.0, 2000.0, (n_robots, n_tasks))
        C_t = rng.uniform(0.0, 2000.0, (n_tasks, n_tasks))
        C_tr = rng.uniform(0.0, 2000.0, (n_tasks, n_robots))
    return Problem.from_matrices(f"random-{seed}", robots, tasks, C_rt, C_t, C_tr, max_tasks=capacity,
                                 max_distance=limit_m, discount=0.95, distance_unit=100.0)


@st.composite
def problems(draw, euclidean=st.booleans()):
    """Small problems: scalar or per-robot capacity, sometimes exactly as many slots as tasks."""
    n_robots = draw(st.integers(1, 6))
    n_tasks = draw(st.integers(1, 30))
    if draw(st.booleans()):
        capacity = [1] * n_robots
        for _ in range(n_tasks - n_robots if n_tasks > n_robots else 0):
            capacity[draw(st.integers(0, n_robots - 1))] += 1
        capacity = [c + draw(st.sampled_from([0, 0, 1])) for c in capacity]
    else:
        capacity = -(-n_tasks // n_robots) + draw(st.integers(0, 2))
    limit_m = draw(st.sampled_from([None, 1500.0, 3000.0, 6000.0]))
    return random_problem(draw(st.integers(0, 2**32 - 1)), n_robots, n_tasks, capacity, limit_m, draw(euclidean))
