"""LRCA: released routes in reference mode; by default the auction's routes from the full-route gain."""


import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mrtpp.baselines.tasks.lrca import LRCASolver, reference_route_marginal_gain, route_marginal_gain
from mrtpp.methods.auction import AuctionSolver, memory_aware_bid, reference_memory_aware_bid
from mrtpp.core.stopping import StoppingRule
from auction_cases import FIXTURES, assignment_violations, fixture, problems


@pytest.mark.parametrize("name", FIXTURES)
def test_reference_mode_returns_the_released_routes(auction_fixture, name):
    problem, expected = fixture(auction_fixture, name)
    assert LRCASolver(compat="reference").solve(problem).routes == expected["lrca"]["routes"]


@pytest.mark.parametrize("name", FIXTURES)
def test_default_mode_gives_the_auction_routes(auction_fixture, name):
    # The bids are equal up to rounding (next test); on these fixtures no decision falls within it.
    problem, _ = fixture(auction_fixture, name)
    solution = LRCASolver().solve(problem, stop=StoppingRule(10.0), seed=0)
    assert assignment_violations(problem, solution) == []
    assert solution.routes == AuctionSolver().solve(problem).routes


def read_only(*arrays):
    for array in arrays:
        array.flags.writeable = False
    return arrays


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_route=st.integers(0, 15), limit_m=st.sampled_from([np.inf, 8000.0]))
def test_full_route_gain_equals_the_memory_aware_bid(seed, n_route, limit_m):
    rng = np.random.default_rng(seed)
    n_tasks = 16
    C_rt, C_t, C_tr = read_only(rng.uniform(0, 2000, (1, n_tasks)), rng.uniform(0, 2000, (n_tasks, n_tasks)),
                                rng.uniform(0, 2000, (n_tasks, 1)))
    route = rng.permutation(n_tasks).astype(np.int64)
    task = int(route[-1])
    length = 0.0
    if n_route:
        length += C_rt[0, route[0]]
        for here, there in zip(route[:n_route - 1], route[1:n_route]):
            length += C_t[here, there]
    args = (0, task, route, n_route, length, C_rt, C_t, C_tr, limit_m, 0.95)
    assert route_marginal_gain(*args, 1000.0) == pytest.approx(memory_aware_bid(*args, 1000.0), rel=1e-12)
    km = read_only(*(m / 1000.0 for m in (C_rt, C_t, C_tr)))
    ref_args = (0, task, route, n_route, length / 1000.0, *km, np.inf, 0.95, 1000.0)
    assert reference_route_marginal_gain(*ref_args) == pytest.approx(reference_memory_aware_bid(*ref_args),
                                                                     rel=1e-12)


@settings(max_examples=100, deadline=None)
@given(problems())
def test_default_mode_is_valid_and_matches_the_auction_on_random_problems(problem):
    solution = LRCASolver().solve(problem)
    assert assignment_violations(problem, solution) == []
    assert solution.routes == AuctionSolver().solve(problem).routes
