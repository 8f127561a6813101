"""auction-hgs, the genetic search after auction-ls: an optimal split, valid offspring, never worse than its start."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mrtpp.methods import hgs
from mrtpp.core.bounds import search_bound_m
from mrtpp.core.errors import InputError
from mrtpp.sources.formats import literature_problem
from mrtpp.methods.hgs import AuctionHGSSolver
from mrtpp.methods.local_search import AuctionLSSolver, joined_matrix
from mrtpp.core.outcome import StopReason
from mrtpp.core.problem import Problem, Solution, evaluate
from mrtpp.core.stopping import StoppingRule
from mrtpp.core.registry import task_solver
from small_instances import non_metric_problem, route_m
from auction_cases import fixture


def sorted_desc(distances):
    return sorted(distances, reverse=True)


def shared_depot_problem(seed: int, n_robots: int, n_tasks: int) -> Problem:
    """Every robot at one depot with the same legs and no limits (the literature's case), non-metric legs."""
    rng = np.random.default_rng(seed)
    points = rng.uniform(0.0, 1000.0, (n_tasks + 1, 2))
    legs = np.hypot(*(points[:, None] - points[None]).transpose(2, 0, 1)) * rng.uniform(0.3, 2.0, (n_tasks + 1,) * 2)
    C_rt = np.repeat(legs[:1, 1:], n_robots, axis=0)
    C_tr = np.repeat(legs[1:, :1], n_robots, axis=1)
    return Problem.from_matrices(f"shared-{seed}", np.repeat(points[:1], n_robots, axis=0), points[1:], C_rt,
                                 legs[1:, 1:], C_tr, max_tasks=n_tasks, max_distance=None)


def cuts(size: int, parts: int):
    """Every way to cut ``size`` consecutive positions into ``parts`` segments, some possibly empty."""
    for bars in itertools.combinations_with_replacement(range(size + 1), parts - 1):
        ends = (0, *bars, size)
        yield [(ends[k], ends[k + 1]) for k in range(parts)]


def brute_force_split(problem: Problem, giant, order):
    """The least (largest, total) over every cut of ``giant`` whose ``k``-th segment goes to ``order[k]``."""
    best = (math.inf, math.inf)
    for cut in cuts(len(giant), len(order)):
        lengths = []
        for robot, (i, j) in zip(order, cut):
            segment = [int(t) for t in giant[i:j]]
            length = route_m(problem, robot, segment)
            if len(segment) > problem.max_tasks[robot] or length > problem.max_distance[robot]:
                break
            lengths.append(length)
        else:
            best = min(best, (max(lengths), sum(lengths)))
    return best


def split(problem: Problem, giant, order, limited=True):
    capacity = int(min(problem.max_tasks.max(), problem.n_tasks))
    routes = np.zeros((problem.n_robots, capacity), dtype=np.int64)
    n_route = np.zeros(problem.n_robots, dtype=np.int64)
    z = hgs._split(np.asarray(giant, dtype=np.int64), np.asarray(order, dtype=np.int64), joined_matrix(problem),
                   problem.max_tasks, problem.max_distance, problem.n_tasks, limited, routes, n_route)
    return z, [routes[r, :n_route[r]].tolist() for r in range(problem.n_robots)]


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 3), st.integers(1, 7), st.sampled_from([0.0, 0.3]),
       st.booleans())
def test_the_split_is_optimal_for_its_robot_order(seed, n_robots, n_tasks, shortcut, limits):
    problem = non_metric_problem(seed, n_robots, n_tasks, 0.3, shortcut, limits)
    rng = np.random.default_rng(seed)
    giant, order = rng.permutation(n_tasks), rng.permutation(n_robots)
    largest, total = brute_force_split(problem, giant, order)
    z, routes = split(problem, giant, order)
    if largest == math.inf:
        assert z == math.inf
        return
    assert z == pytest.approx(largest, rel=1e-12)
    # the routes are the cut: the giant tour in order, within the limits, of largest z and least total
    assert sum((routes[robot] for robot in order), []) == giant.tolist()
    result = evaluate(problem, Solution(routes))
    assert result.feasible and result.complete
    assert result.max_distance_m == z
    assert result.total_distance_m == pytest.approx(total, rel=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 3), st.integers(1, 7))
def test_with_one_depot_the_split_is_the_best_cut_over_any_assignment(seed, n_robots, n_tasks):
    problem = shared_depot_problem(seed, n_robots, n_tasks)
    giant = np.random.default_rng(seed).permutation(n_tasks)
    over_orders = min(brute_force_split(problem, giant, order)[0]
                      for order in itertools.permutations(range(n_robots)))
    assert split(problem, giant, range(n_robots))[0] == pytest.approx(over_orders, rel=1e-12)


def test_a_split_without_a_cut_in_the_limits_says_so():
    problem = non_metric_problem(3, 2, 6, 0.2, 0.1, limits=True)
    tight = Problem.from_matrices("tight", problem.robots, problem.tasks, problem.C_rt, problem.C_t, problem.C_tr,
                                  max_tasks=problem.max_tasks.tolist(), max_distance=1e-3)
    giant, order = np.arange(6), np.arange(2)
    assert split(tight, giant, order)[0] == math.inf
    z, routes = split(tight, giant, order, limited=False)
    assert z == split(problem, giant, order, limited=False)[0] < math.inf
    assert all(len(route) <= cap for route, cap in zip(routes, tight.max_tasks))


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 40))
def test_order_crossover_keeps_the_first_parents_segment_and_the_seconds_order(seed, size):
    rng = np.random.default_rng(seed)
    first, second = rng.permutation(size), rng.permutation(size)
    begin, end = (int(v) for v in rng.integers(size, size=2))
    child = np.empty(size, dtype=np.int64)
    hgs._order_crossover(first, second, begin, end, child, np.zeros(size, dtype=np.bool_))
    assert sorted(child) == list(range(size))
    kept = [(begin + m) % size for m in range((end - begin) % size + 1)]
    assert all(child[m] == first[m] for m in kept)
    rest = [m for m in ((end + 1 + t) % size for t in range(size)) if m not in kept]
    assert [child[m] for m in rest] == [t for t in np.roll(second, -(end + 1)) if t not in set(first[kept])]


def test_broken_pairs_see_routes_not_robot_names_on_a_shared_depot():
    problem = shared_depot_problem(5, 3, 9)
    search = hgs._Search(problem, hgs.AuctionHGSSettings(population=3, offspring=3), 0, math.inf)
    routes = [[0, 1, 2], [3, 4, 5], [6, 7, 8]]
    for listed in (routes, routes[::-1], [[0, 1, 2], [3, 5, 4], [6, 7, 8]]):
        search.seed_with(listed)
    distance = search.dist[:3, :3]
    assert distance[0, 1] == 0.0 and distance[1, 0] == 0.0  # the same routes on other robots
    assert 0.0 < distance[0, 2] <= 1.0 and distance[0, 2] == distance[2, 0]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 4), st.integers(1, 12), st.booleans())
def test_a_members_giant_tour_splits_back_no_worse(seed, n_robots, n_tasks, limits):
    problem = non_metric_problem(seed, n_robots, n_tasks, 0.3, 0.2, limits)
    start = AuctionLSSolver(iterations=5).solve(problem, seed=seed)
    search = hgs._Search(problem, hgs.AuctionHGSSettings(population=3, offspring=3), seed, math.inf)
    search.seed_with(start.routes)
    member = search.best
    if not member.feasible:
        return
    assert sorted(member.giant.tolist()) == list(range(n_tasks))
    z, _ = split(problem, member.giant, member.order)
    assert z <= member.lengths.max()


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 4), st.integers(1, 14), st.sampled_from([0.0, 0.2, 0.5]),
       st.booleans())
def test_valid_on_non_metric_instances_and_never_worse_than_its_start(seed, n_robots, n_tasks, detour, limits):
    problem = non_metric_problem(seed, n_robots, n_tasks, detour, 0.2, limits)
    start = evaluate(problem, AuctionLSSolver().solve(problem, seed=seed))
    solution = AuctionHGSSolver(generations=15).solve(problem, seed=seed)
    result = evaluate(problem, solution)
    assert result.complete
    assert all(len(route) <= cap for route, cap in zip(solution.routes, problem.max_tasks))
    assert solution.info["start_largest_m"] == start.max_distance_m
    if start.feasible:
        assert result.feasible, result.violations
        assert sorted_desc(result.distances_m) <= sorted_desc(start.distances_m)
        assert result.max_distance_m >= search_bound_m(problem) - 1e-9 * result.max_distance_m
    assert solution.outcome.stopped_by in (StopReason.ITERATIONS, StopReason.LOWER_BOUND)


def test_own_depots_and_binding_limits_on_a_fixture(auction_fixture):
    problem, _ = fixture(auction_fixture, "T30R5-s2-exact")
    tight = Problem.from_matrices("tight", problem.robots, problem.tasks, problem.C_rt, problem.C_t, problem.C_tr,
                                  max_tasks=7, max_distance=problem.max_distance.tolist())
    start = evaluate(tight, AuctionLSSolver().solve(tight, seed=1))
    solution = AuctionHGSSolver(generations=40).solve(tight, seed=1)
    result = evaluate(tight, solution)
    assert result.feasible and result.complete
    assert max(len(route) for route in solution.routes) <= 7
    assert sorted_desc(result.distances_m) <= sorted_desc(start.distances_m)


def test_without_a_feasible_plan_the_routes_stay_complete_within_max_tasks_and_no_longer():
    problem = non_metric_problem(3, 2, 6, 0.2, 0.1, limits=True)
    tight = Problem.from_matrices("tight", problem.robots, problem.tasks, problem.C_rt, problem.C_t, problem.C_tr,
                                  max_tasks=problem.max_tasks.tolist(), max_distance=1e-3)
    start = AuctionLSSolver().solve(tight, seed=0)
    solution = AuctionHGSSolver(generations=10).solve(tight, seed=0)
    result = evaluate(tight, solution)
    assert result.complete and not result.feasible
    assert all(len(route) <= cap for route, cap in zip(solution.routes, tight.max_tasks))
    assert sorted_desc(result.distances_m) <= sorted_desc(evaluate(tight, start).distances_m)
    assert solution.info["generations"] == 10 and solution.info["infeasible_offspring"] > 0


def test_same_seed_same_routes():
    problem = literature_problem("mtsp51-m3")
    first = AuctionHGSSolver(generations=40).solve(problem, seed=3)
    again = AuctionHGSSolver(generations=40).solve(problem, seed=3)
    assert first.routes == again.routes and first.info == again.info
    assert first.outcome.stopped_by is StopReason.ITERATIONS and first.info["generations"] == 40


def test_the_search_beats_its_start_on_a_literature_instance():
    problem = literature_problem("mtsp51-m3")
    solution = AuctionHGSSolver().solve(problem, seed=0)
    result = evaluate(problem, solution)
    assert result.feasible and result.complete
    assert result.max_distance_m < solution.info["start_largest_m"]
    assert solution.info["generations"] == hgs.DEFAULT_GENERATIONS


def test_a_budget_without_generations_runs_until_it_is_spent():
    problem = literature_problem("mtsp51-m3")  # its bound (the farthest round trip) is far below any tour
    solution = AuctionHGSSolver().solve(problem, stop=StoppingRule(10.0, 0.3), seed=0)
    assert solution.outcome.stopped_by is StopReason.BUDGET and solution.info["generations"] > 0
    assert evaluate(problem, solution).feasible
    capped = AuctionHGSSolver(generations=3).solve(problem, stop=StoppingRule(10.0, 5.0), seed=0)
    assert capped.outcome.stopped_by is StopReason.ITERATIONS and capped.info["generations"] == 3
    sized = AuctionHGSSolver(generations=400).solve(problem, seed=0)
    assert sized.info["population"] == round(400 / hgs.GENERATIONS_PER_MEMBER)


def test_reaching_the_bound_ends_the_search():
    problem = literature_problem("mtsp51-m10")  # its optimum is the farthest task's round trip
    solution = AuctionHGSSolver().solve(problem, stop=StoppingRule(10.0, 5.0), seed=0)
    assert solution.outcome.stopped_by is StopReason.LOWER_BOUND
    assert evaluate(problem, solution).max_distance_m <= solution.info["search_bound_m"]


def test_registered_as_an_anytime_solver():
    cls = task_solver("auction-hgs")
    assert cls is AuctionHGSSolver and cls.anytime


@pytest.mark.parametrize("settings_", [{"generations": -1}, {"generations": 2.5}, {"budget_s": 1.0},
                                       {"population": 0}, {"offspring": True},
                                       {"neighbours": 0}, {"restart_after": 0}])
def test_bad_settings_are_input_errors(settings_):
    with pytest.raises(InputError, match="auction-hgs"):
        AuctionHGSSolver(**settings_)
