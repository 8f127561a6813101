"""auction-ls, the min-max local search after the auction: every move keeps the solution valid and never lengthens the sorted route lengths."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mrtpp.methods import local_search as ls
from mrtpp.methods.auction import AuctionSolver
from mrtpp.core.errors import InputError
from mrtpp.methods.local_search import AuctionLSSolver
from mrtpp.core.outcome import StopReason
from mrtpp.core.problem import Solution, evaluate
from mrtpp.core.stopping import StoppingRule
from mrtpp.core.registry import task_solver
from auction_cases import fixture, problems


def sorted_desc(distances):
    return sorted(distances, reverse=True)


class State:
    """The search's arrays for one solution, set up as ``search_routes`` sets them up."""

    def __init__(self, problem, routes):
        self.problem = problem
        self.n_tasks = problem.n_tasks
        self.capacity = max(int(min(problem.max_tasks.max(), problem.n_tasks)), max(map(len, routes)))
        n_robots = problem.n_robots
        self.D = ls.joined_matrix(problem)
        self.near_task, self.near_depot = ls.neighbour_lists(
            problem.C_t + problem.C_t.T, problem.C_rt.T + problem.C_tr, min(4, problem.n_tasks - 1),
            min(2, n_robots))
        self.seq = np.zeros((n_robots, self.capacity + 2), dtype=np.int64)
        self.n_route = np.array([len(r) for r in routes], dtype=np.int64)
        self.length = np.zeros(n_robots)
        self.fwd = np.zeros((n_robots, self.capacity + 2))
        self.route_of = np.zeros(problem.n_tasks, dtype=np.int64)
        self.pos_of = np.zeros(problem.n_tasks, dtype=np.int64)
        self.buf_a = np.empty(2 * self.capacity, dtype=np.int64)
        self.buf_b = np.empty(2 * self.capacity, dtype=np.int64)
        for robot, route in enumerate(routes):
            self.seq[robot, 1:len(route) + 1] = route
            self.refresh(robot)

    def refresh(self, robot):
        ls._refresh_route(robot, self.seq, self.n_route, self.length, self.fwd, self.route_of, self.pos_of, self.D,
                          self.n_tasks)

    def routes(self):
        return [self.seq[r, 1:self.n_route[r] + 1].tolist() for r in range(self.problem.n_robots)]

    def commit(self, move):
        return ls._commit_pair(*move, self.seq, self.n_route, self.length, self.fwd, self.route_of, self.pos_of,
                               self.buf_a, self.buf_b, self.D, self.problem.max_tasks, self.problem.max_distance,
                               self.n_tasks)

    def best_inter(self, robot):
        return ls._best_inter(robot, self.seq, self.n_route, self.length, self.fwd, self.route_of, self.pos_of,
                              self.near_task, self.near_depot, self.D, self.problem.max_tasks,
                              self.problem.max_distance, self.n_tasks)

    def improve(self, robot):
        return ls._improve_route(robot, self.seq, self.n_route, self.length, self.fwd, self.route_of, self.pos_of,
                                 self.buf_a, self.D, self.n_tasks)


def check_step(problem, before, state, start_feasible):
    """One move: same tasks, limits kept, kernel lengths equal to the evaluator's, sorted lengths shorter."""
    after = evaluate(problem, Solution(state.routes()))
    assert after.complete
    assert np.array_equal(after.distances_m, state.length)
    assert all(len(route) <= cap for route, cap in zip(state.routes(), problem.max_tasks))
    if start_feasible:
        assert after.feasible, after.violations
    assert sorted_desc(after.distances_m) < sorted_desc(before.distances_m)
    for robot in range(problem.n_robots):
        for pos in range(1, state.n_route[robot] + 1):
            task = state.seq[robot, pos]
            assert state.route_of[task] == robot and state.pos_of[task] == pos
    return after


def random_move(rng, state):
    """Any move of the three kinds between two distinct robots, with positions in range."""
    a, b = rng.choice(state.problem.n_robots, size=2, replace=False)
    n_a, n_b = state.n_route[a], state.n_route[b]
    kind = int(rng.integers(3))
    if kind == ls.KIND_RELOCATE and n_a > 0:
        k = int(rng.integers(1, min(3, n_a) + 1))
        return (kind, a, b, int(rng.integers(1, n_a - k + 2)), k, int(rng.integers(1, n_b + 2)))
    if kind == ls.KIND_SWAP and n_a > 0 and n_b > 0:
        return (kind, a, b, int(rng.integers(1, n_a + 1)), 1, int(rng.integers(1, n_b + 1)))
    return (ls.KIND_TAILS, a, b, int(rng.integers(0, n_a + 1)), 0, int(rng.integers(0, n_b + 1)))


@settings(max_examples=60, deadline=None)
@given(problems(), st.integers(0, 2**32 - 1))
def test_every_committed_move_keeps_the_solution_valid_and_shortens_the_sorted_lengths(problem, seed):
    if problem.n_robots < 2:
        return
    start = AuctionSolver().solve(problem)
    before = evaluate(problem, start)
    state = State(problem, start.routes)
    rng = np.random.default_rng(seed)
    for _ in range(200):
        snapshot = state.routes()
        if state.commit(random_move(rng, state)):
            before = check_step(problem, before, state, before.feasible)
        else:
            assert state.routes() == snapshot


@settings(max_examples=60, deadline=None)
@given(problems())
def test_the_screened_best_moves_pass_the_exact_check(problem):
    # _best_inter prices moves by arc differences; a wrong formula would propose moves the exact check refuses
    start = AuctionSolver().solve(problem)
    before = evaluate(problem, start)
    state = State(problem, start.routes)
    for _ in range(3 * problem.n_tasks):
        robot = int(np.argmax(state.length))
        move = state.best_inter(robot)
        if move[0] < 0:
            break
        assert state.commit(move)
        before = check_step(problem, before, state, before.feasible)


@settings(max_examples=60, deadline=None)
@given(problems())
def test_moves_inside_a_route_keep_its_tasks_and_never_lengthen_it(problem):
    start = AuctionSolver().solve(problem)
    state = State(problem, start.routes)
    for robot in range(problem.n_robots):
        tasks, old = sorted(state.routes()[robot]), state.length[robot]
        state.improve(robot)
        assert sorted(state.routes()[robot]) == tasks
        assert state.length[robot] <= old
        assert evaluate(problem, Solution(state.routes())).distances_m[robot] == state.length[robot]


@settings(max_examples=40, deadline=None)
@given(problems(), st.integers(0, 1000))
def test_the_search_returns_a_valid_solution_no_worse_than_the_auction(problem, seed):
    start = evaluate(problem, AuctionSolver().solve(problem))
    solution = AuctionLSSolver(iterations=20).solve(problem, seed=seed)
    result = evaluate(problem, solution)
    assert result.complete
    assert all(len(route) <= cap for route, cap in zip(solution.routes, problem.max_tasks))
    assert result.feasible or not start.feasible
    assert sorted_desc(result.distances_m) <= sorted_desc(start.distances_m)
    assert solution.info["start_largest_m"] == start.max_distance_m
    assert solution.info["iterations"] == 20 and solution.outcome.stopped_by is StopReason.ITERATIONS


@pytest.mark.parametrize("name, lkh3_minmax_60s_m", [("T30R5-s2-exact", None), ("T200R20-s1-exact", 12035.0),
                                                     ("T500R50-s1-exact", 12297.0)])
def test_fixtures_default_search(auction_fixture, name, lkh3_minmax_60s_m):
    problem, _ = fixture(auction_fixture, name)
    start = evaluate(problem, AuctionSolver().solve(problem))
    solution = AuctionLSSolver().solve(problem, stop=StoppingRule(600.0), seed=0)
    result = evaluate(problem, solution)
    assert result.feasible and result.complete
    assert result.max_distance_m < start.max_distance_m
    assert solution.info["iterations"] == ls.DEFAULT_ITERATIONS
    if lkh3_minmax_60s_m is not None:  # the local search's target: within 0.3% of lkh3-minmax with 60 s
        assert result.max_distance_m <= 1.003 * lkh3_minmax_60s_m


def test_same_seed_same_routes(auction_fixture):
    problem, _ = fixture(auction_fixture, "T200R20-s1-exact")
    first = AuctionLSSolver(iterations=50).solve(problem, seed=7)
    again = AuctionLSSolver(iterations=50).solve(problem, seed=7)
    assert first.routes == again.routes and first.info == again.info and first.outcome == again.outcome


def test_a_budget_without_rounds_runs_until_it_is_spent(auction_fixture):
    problem, _ = fixture(auction_fixture, "T30R5-s2-exact")
    solution = AuctionLSSolver().solve(problem, stop=StoppingRule(10.0, 0.05), seed=0)
    assert solution.outcome.stopped_by is StopReason.BUDGET and solution.info["iterations"] > 0
    assert evaluate(problem, solution).feasible
    capped = AuctionLSSolver(iterations=3).solve(problem, stop=StoppingRule(10.0, 5.0), seed=0)
    assert capped.outcome.stopped_by is StopReason.ITERATIONS and capped.info["iterations"] == 3


def test_registered_as_an_anytime_solver():
    cls = task_solver("auction-ls")
    assert cls is AuctionLSSolver and cls.anytime


@pytest.mark.parametrize("settings_", [{"iterations": -1}, {"iterations": 2.5}, {"budget_s": 1.0},
                                       {"neighbours": 0}])
def test_bad_settings_are_input_errors(settings_):
    with pytest.raises(InputError, match="auction-ls"):
        AuctionLSSolver(**settings_)
