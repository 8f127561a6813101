"""The auction loop's incremental bookkeeping (mrtpp/methods/auction_bids.py) changes no route, in either mode.

Two references, for the auction's and LRCA's bid rules alike:

- ``tests/data/auction-incremental/cases.json``: 160 small seeded problems (Euclidean, asymmetric
  random and whole-multiple matrices with many equal bids; binding and loose ``max_tasks`` and
  ``max_distance``) with the routes and ``info`` of the loop that visits every robot every round, in
  both compat modes: ``make_cases.py`` beside them ran ``mrtpp/methods/auction.py`` of commit 1c3beb9
  (``git show 1c3beb9:mrtpp/methods/auction.py``), not the code under test.
- :func:`plain_default_loop` below: the default-mode rounds written out in plain Python, every robot
  looked at every round, with one lazily rescored ``heapq`` per robot and the crossover review, on
  problems drawn here; it shares only the bid rules with the solvers.
"""

import heapq
import json
import math

import numpy as np
import pytest

from repo_paths import TEST_DATA

from mrtpp.baselines.tasks.lrca import reference_route_marginal_gain, route_marginal_gain
from mrtpp.methods.auction import REVIEW_BID_GAP, memory_aware_bid, reference_memory_aware_bid, run_auction
from mrtpp.methods.auction_bids import _sort_positions, new_candidates, new_leader, update_leader
from mrtpp.core.problem import Problem

RULES = {"auction": (memory_aware_bid, reference_memory_aware_bid),
         "lrca": (route_marginal_gain, reference_route_marginal_gain)}


CASES = TEST_DATA / "auction-incremental" / "cases.json"


@pytest.fixture(scope="module")
def cases():
    return json.loads(CASES.read_text())


def problem_of(data: dict) -> Problem:
    return Problem.from_matrices(f"case-{data['seed']}", data["robots"], data["tasks"], data["C_rt"], data["C_t"],
                                 data["C_tr"], max_tasks=data["max_tasks"], max_distance=data["max_distance"],
                                 discount=data["discount"], distance_unit=data["distance_unit"])


@pytest.mark.parametrize("solver", sorted(RULES))
@pytest.mark.parametrize("compat", ["default", "reference"])
def test_routes_and_counts_match_the_stored_cases(cases, solver, compat):
    mismatched = []
    for data in cases:
        expected = data["expected"][f"{solver}/{compat}"]
        try:
            solution = run_auction(problem_of(data), *RULES[solver], compat)
        except RuntimeError as error:
            got = {"error": str(error)}
        else:
            got = {"routes": solution.routes, "info": solution.info}
        if got != expected:
            mismatched.append(data["seed"])
    assert mismatched == []


def test_the_stored_cases_bind_limits_and_cross_over(cases):
    # what the comparison above covers: crossovers, full capacities, over-limit bids, ties
    default = [data["expected"]["auction/default"] for data in cases]
    assert sum(outcome["info"]["crossovers"] > 0 for outcome in default) >= 40
    assert sum(len(route) == cap for data, outcome in zip(cases, default)
               for route, cap in zip(outcome["routes"], data["max_tasks"])) >= 200
    assert sum(data["max_distance"] is not None and data["max_distance"] < 1000.0 for data in cases) >= 40
    assert sum(data["kind"] == "multiples" for data in cases) >= 40


def plain_default_loop(problem: Problem, bid) -> tuple[list[list[int]], dict]:
    """Default-mode rounds in plain Python: the routes and ``info`` the solver must return.

    Every round every robot whose choice was assigned (or who won) refreshes its bid: taken tasks
    leave the top of its heap, a top scored for an older route is rescored, until a fresh one leads
    (a rebuilt heap after the robot's route got shorter); the highest bid wins, the lower robot id
    on ties; a competitor with the same choice, a route and a bid within the review gap (the highest,
    lower id on ties) takes the task if the winner's new leg crosses its route and the swap
    shortens both straight-line routes.
    """
    n_robots, n_tasks = problem.n_robots, problem.n_tasks
    C_rt, C_t, C_tr = problem.C_rt, problem.C_t, problem.C_tr
    routes = [[] for _ in range(n_robots)]
    length = [0.0] * n_robots
    version = [0] * n_robots
    heaps = [[] for _ in range(n_robots)]
    rebuild = [True] * n_robots
    stale = [True] * n_robots
    choice, best = [-1] * n_robots, [-1.0] * n_robots
    assigned = [False] * n_tasks
    counts = {"rounds": 0, "crossovers": 0, "bids_computed": 0}

    def score(robot, task):
        counts["bids_computed"] += 1
        return bid(robot, task, np.array(routes[robot] + [0], dtype=np.int64), len(routes[robot]), length[robot],
                   C_rt, C_t, C_tr, problem.max_distance[robot], problem.discount, problem.distance_unit)

    def refresh(robot):
        choice[robot], best[robot] = -1, -1.0
        if len(routes[robot]) >= problem.max_tasks[robot]:
            return
        heap = heaps[robot]
        if rebuild[robot]:
            heap[:] = [(-score(robot, j), j, version[robot]) for j in range(n_tasks) if not assigned[j]]
            heapq.heapify(heap)
            rebuild[robot] = False
        while heap:
            negated, task, stamp = heap[0]
            if assigned[task]:
                heapq.heappop(heap)
            elif stamp == version[robot]:
                choice[robot], best[robot] = task, -negated
                return
            else:
                heapq.heapreplace(heap, (-score(robot, task), task, version[robot]))

    def straight(robot, tasks):
        total, here = 0.0, problem.robots[robot]
        for task in tasks:
            dx, dy = problem.tasks[task, 0] - here[0], problem.tasks[task, 1] - here[1]
            total += math.sqrt(dx * dx + dy * dy)
            here = problem.tasks[task]
        return total

    def crosses(a, b, c, d):
        if max(a[0], b[0]) >= min(c[0], d[0]) and max(c[0], d[0]) >= min(a[0], b[0]) \
                and max(a[1], b[1]) >= min(c[1], d[1]) and max(c[1], d[1]) >= min(a[1], b[1]):
            side_c = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
            side_d = (b[0] - a[0]) * (d[1] - a[1]) - (d[0] - a[0]) * (b[1] - a[1])
            side_a = (d[0] - c[0]) * (a[1] - c[1]) - (a[0] - c[0]) * (d[1] - c[1])
            side_b = (d[0] - c[0]) * (b[1] - c[1]) - (b[0] - c[0]) * (d[1] - c[1])
            return side_c * side_d <= 0.0 and side_a * side_b <= 0.0
        return False

    def review(top, task):
        partner = -1
        for robot in range(n_robots):
            if robot != top and choice[robot] == task and routes[robot] \
                    and best[top] - best[robot] < REVIEW_BID_GAP and (partner < 0 or best[robot] > best[partner]):
                partner = robot
        if partner < 0:
            return -1, -1
        start = problem.tasks[routes[top][-1]] if routes[top] else problem.robots[top]
        legs = [problem.robots[partner]] + [problem.tasks[j] for j in routes[partner]]
        crossing = next((k for k in range(len(routes[partner]))
                         if crosses(start, problem.tasks[task], legs[k], legs[k + 1])), -1)
        if crossing < 0 or len(routes[top]) + len(routes[partner]) - crossing > problem.max_tasks[top]:
            return -1, -1
        before = straight(top, routes[top] + [task]) + straight(partner, routes[partner])
        after = (straight(top, routes[top] + routes[partner][crossing:])
                 + straight(partner, routes[partner][:crossing] + [task]))
        return (partner, crossing) if after < before else (-1, -1)

    def route_length(robot):
        total, here = 0.0, -1
        for task in routes[robot]:
            total += C_rt[robot, task] if here < 0 else C_t[here, task]
            here = task
        return total

    for _ in range(n_tasks):
        for robot in range(n_robots):
            if stale[robot]:
                refresh(robot)
                stale[robot] = False
        bidders = [robot for robot in range(n_robots) if choice[robot] >= 0]
        if not bidders:
            break
        top = max(bidders, key=lambda robot: (best[robot], -robot))
        task = choice[top]
        winner = top
        partner, crossing = review(top, task)
        if partner >= 0:
            routes[top] += routes[partner][crossing:]
            del routes[partner][crossing:]
            for robot in (top, partner):
                length[robot] = route_length(robot)
                version[robot] += 1
                stale[robot] = True
            rebuild[partner] = True
            winner = partner
            counts["crossovers"] += 1
        length[winner] += C_rt[winner, task] if not routes[winner] else C_t[routes[winner][-1], task]
        routes[winner].append(task)
        version[winner] += 1
        assigned[task] = True
        for robot in range(n_robots):
            if choice[robot] == task or robot == winner:
                stale[robot] = True
        counts["rounds"] += 1
    return routes, counts


def drawn_problem(seed: int) -> Problem:
    """Up to 10 robots and 70 tasks, drawn here (not among the stored cases): Euclidean, asymmetric
    or whole-multiple matrices, exactly as many slots as tasks or a few more, a binding limit or none."""
    rng = np.random.default_rng(10_000 + seed)
    n_robots, n_tasks = int(rng.integers(1, 11)), int(rng.integers(1, 71))
    robots, tasks = rng.uniform(0.0, 800.0, (n_robots, 2)), rng.uniform(0.0, 800.0, (n_tasks, 2))
    shapes = ((n_robots, n_tasks), (n_tasks, n_tasks), (n_tasks, n_robots))
    kind = seed % 3
    if kind == 0:
        C_rt = np.hypot(*(robots[:, None] - tasks[None]).transpose(2, 0, 1))
        C_t = np.hypot(*(tasks[:, None] - tasks[None]).transpose(2, 0, 1))
        C_tr = C_rt.T.copy()
    elif kind == 1:
        C_rt, C_t, C_tr = (rng.uniform(0.0, 1500.0, shape) for shape in shapes)
    else:
        robots, tasks = (rng.integers(0, 4, (n, 2)) * 200.0 for n in (n_robots, n_tasks))
        C_rt, C_t, C_tr = (rng.integers(1, 4, shape) * 200.0 for shape in shapes)
    capacity = np.ones(n_robots, dtype=int)
    for _ in range(max(0, n_tasks - n_robots) + int(rng.integers(0, 3))):
        capacity[rng.integers(0, n_robots)] += 1
    limit = None if seed % 4 == 0 else float(rng.uniform(800.0, 3000.0))
    return Problem.from_matrices(f"drawn-{seed}", robots, tasks, C_rt, C_t, C_tr, max_tasks=capacity,
                                 max_distance=limit, discount=0.9, distance_unit=500.0)


@pytest.mark.parametrize("solver", sorted(RULES))
def test_default_mode_matches_the_plain_round_loop(solver):
    mismatched = []
    for seed in range(60):
        problem = drawn_problem(seed)
        routes, counts = plain_default_loop(problem, RULES[solver][0])
        solution = run_auction(problem, *RULES[solver], "default")
        if solution.routes != routes or {k: solution.info[k] for k in counts} != counts:
            mismatched.append(seed)
    assert mismatched == []


def test_the_drawn_problems_cross_over_and_tie():
    crossovers = ties = 0
    for seed in range(60):
        problem = drawn_problem(seed)
        crossovers += run_auction(problem, *RULES["auction"], "default").info["crossovers"] > 0
        ties += len(np.unique(problem.C_rt)) < problem.C_rt.size
    assert crossovers >= 15 and ties >= 20


def sort_case(kind: int, n: int, rng) -> np.ndarray:
    if kind == 0:
        return rng.random(n)
    if kind == 1:
        return np.rint(rng.random(n) * 4) / 4  # many equal scores
    if kind == 2:
        return rng.normal(size=n) * 1e300  # both signs, keys spanning more than 2**63
    if kind == 3:
        return np.where(rng.random(n) < 0.5, -0.0, 0.0) + (rng.random(n) < 0.2)  # -0.0 ties 0.0
    if kind == 4:
        return np.concatenate([np.full(n // 2, 0.5), rng.random(n - n // 2) * 1e-300])  # one crowded range
    return rng.choice([-np.inf, np.inf, 1.0, -1.0, 5e-324, -5e-324, 0.0, 0.7], n)


def test_candidate_sort_is_descending_score_then_position():
    rng = np.random.default_rng(3)
    c = new_candidates(1, 2000)
    for trial in range(120):
        n = int(rng.integers(0, 2000))
        scores = sort_case(trial % 6, n, rng)
        c.scores[:n] = scores
        order = _sort_positions(c, n)[:n]
        assert order.tolist() == np.lexsort((np.arange(n), -scores)).tolist()


def test_leader_is_the_highest_bid_lowest_robot_on_ties():
    rng = np.random.default_rng(4)
    for n_robots in (1, 2, 5, 8, 13):
        leader = new_leader(n_robots)
        choice = np.full(n_robots, -1, dtype=np.int64)
        bids = np.full(n_robots, -1.0)
        for _ in range(200):
            robot = int(rng.integers(0, n_robots))
            choice[robot] = int(rng.integers(-1, 3))
            bids[robot] = float(rng.integers(0, 4)) / 4 if choice[robot] >= 0 else -1.0
            update_leader(leader, robot, choice, bids)
            bidders = [r for r in range(n_robots) if choice[r] >= 0]
            expected = max(bidders, key=lambda r: (bids[r], -r)) if bidders else -1
            assert leader.tree[1] == expected
