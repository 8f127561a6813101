"""Small non-metric instances that are feasible by construction, and their optimum by enumeration.

Shared by the bound and the exact-solver tests: the enumeration shares no code with either.
"""

import itertools
import math

import numpy as np
from hypothesis import strategies as st

from mrtpp.core.problem import Problem


def route_m(problem: Problem, robot: int, order) -> float:
    """Depot, tasks in ``order``, back to the same depot (0 for no tasks)."""
    if not order:
        return 0.0
    inner = sum(problem.C_t[a, b] for a, b in zip(order[:-1], order[1:]))
    return float(problem.C_rt[robot, order[0]] + inner + problem.C_tr[order[-1], robot])


def enumerated_optimum_m(problem: Problem) -> float:
    """The least largest route over every assignment of tasks to robots and every visiting order,
    within ``max_tasks`` and ``max_distance`` (``inf`` when nothing is feasible)."""
    R, T = problem.n_robots, problem.n_tasks
    shortest: dict[tuple[int, tuple[int, ...]], float] = {}

    def best(robot: int, tasks: tuple[int, ...]) -> float:
        if (robot, tasks) not in shortest:
            shortest[robot, tasks] = min(route_m(problem, robot, order) for order in itertools.permutations(tasks))
        return shortest[robot, tasks]

    optimum = math.inf
    for owner in itertools.product(range(R), repeat=T):
        groups = [tuple(j for j in range(T) if owner[j] == i) for i in range(R)]
        if any(len(group) > problem.max_tasks[i] for i, group in enumerate(groups)):
            continue
        lengths = [best(i, group) for i, group in enumerate(groups)]
        if all(length <= problem.max_distance[i] for i, length in enumerate(lengths)):
            optimum = min(optimum, max(lengths))
    return optimum


def non_metric_problem(seed: int, n_robots: int, n_tasks: int, detour: float, shortcut: float,
                       limits: bool) -> Problem:
    """Euclidean legs, then a share ``detour`` of them made 1.3-3x longer (a path through a neighbour
    beats them) and a share ``shortcut`` 0.1-0.7x as long (paths through them beat direct legs), each
    ordered pair on its own (asymmetric). Per-robot ``max_tasks`` add up to at least ``T``; with
    ``limits``, each ``max_distance`` is 1-1.3x the robot's route in a random capacity-respecting
    solution, which therefore stays feasible."""
    rng = np.random.default_rng(seed)
    points = rng.uniform(0.0, 1000.0, (n_robots + n_tasks, 2))
    legs = np.hypot(*(points[:, None] - points[None]).transpose(2, 0, 1))
    draw = rng.uniform(size=legs.shape)
    legs = np.where(draw < detour, legs * rng.uniform(1.3, 3.0, legs.shape), legs)
    legs = np.where(draw > 1.0 - shortcut, legs * rng.uniform(0.1, 0.7, legs.shape), legs)
    R = n_robots
    C_rt, C_t, C_tr = legs[:R, R:], legs[R:, R:], legs[R:, :R]
    capacity = rng.integers(1, n_tasks + 1, R)
    while capacity.sum() < n_tasks:
        capacity[rng.integers(R)] += 1
    limit = [None] * R
    if limits:
        slots = rng.permutation(np.repeat(np.arange(R), capacity))[:n_tasks]
        order = rng.permutation(n_tasks)
        shell = Problem.from_matrices("shell", points[:R], points[R:], C_rt, C_t, C_tr, max_tasks=capacity.tolist(),
                                      max_distance=None)
        for i in range(R):
            length = route_m(shell, i, [int(j) for j in order[slots == i]])
            limit[i] = length * rng.uniform(1.0, 1.3) if length > 0 else float(rng.uniform(1.0, 3000.0))
    return Problem.from_matrices(f"non-metric-{seed}", points[:R], points[R:], C_rt, C_t, C_tr,
                                 max_tasks=capacity.tolist(), max_distance=limit)


@st.composite
def small_problems(draw, max_tasks: int = 7, max_robots: int = 3):
    """``non_metric_problem`` with T <= ``max_tasks``, R <= ``max_robots``."""
    return non_metric_problem(draw(st.integers(0, 2**32 - 1)), draw(st.integers(1, max_robots)),
                              draw(st.integers(1, max_tasks)), draw(st.sampled_from([0.0, 0.2, 0.5])),
                              draw(st.sampled_from([0.0, 0.1, 0.3])), draw(st.booleans()))


def euclidean_problem(seed: int, n_robots: int = 3, n_tasks: int = 12, **limits) -> Problem:
    """Robots in a strip at the right, tasks in a square; straight-line costs (triangle inequality holds)."""
    rng = np.random.default_rng(seed)
    robots = np.c_[rng.uniform(6000, 6100, n_robots), rng.uniform(0, 4000, n_robots)]
    tasks = rng.uniform(0, 4000, (n_tasks, 2))
    C_rt = np.hypot(*(robots[:, None] - tasks[None]).transpose(2, 0, 1))
    C_t = np.hypot(*(tasks[:, None] - tasks[None]).transpose(2, 0, 1))
    return Problem.from_matrices(f"euclid-{seed}", robots, tasks, C_rt, C_t, C_rt.T.copy(), **limits)


def uniform_cost_problem(seed: int, n_robots: int, n_tasks: int, max_tasks: int) -> Problem:
    """Independent uniform costs in [0, 4 km): asymmetric, and the triangle inequality fails by kilometres."""
    rng = np.random.default_rng(seed)
    robots = rng.uniform(0, 4000, (n_robots, 2))
    tasks = rng.uniform(0, 4000, (n_tasks, 2))
    C_rt = rng.uniform(0, 4000, (n_robots, n_tasks))
    C_t = rng.uniform(0, 4000, (n_tasks, n_tasks))
    np.fill_diagonal(C_t, 0.0)
    C_tr = rng.uniform(0, 4000, (n_tasks, n_robots))
    return Problem.from_matrices(f"non-metric-{seed}", robots, tasks, C_rt, C_t, C_tr, max_tasks=max_tasks,
                                 max_distance=None)
