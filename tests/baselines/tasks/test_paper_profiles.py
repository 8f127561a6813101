"""Paper profiles of the Table I baselines and their improved variants.

CBBA without bid warping stops at a repeated state and the harness scores it as a timeout; MILP + LKH-3
without a capacity row takes a documented choice among the bottleneck-optimal assignments; OR-Tools can
be handed the released adapter's truncated kilometre costs.
"""

import inspect
import itertools
import math

import numpy as np
import pytest

from mrtpp.baselines.tasks.cbba import CBBASolver, CBBAWarpedSolver, _State, cbba_round
from mrtpp.baselines.tasks.milp_lkh3 import MILPLKH3CapacitySolver, MILPLKH3Solver, bottleneck_milp, nearest_depot
from mrtpp.baselines.tasks.ortools_routing import ORToolsMinMaxSolver, ORToolsSolver, _node_matrix
from mrtpp.core import registry
from mrtpp.harness.config import SolverEntry, load_config
from mrtpp.harness.isolation import SolveOutcome
from mrtpp.experiments.grid import Job, make_row
from mrtpp.core.errors import InputError
from mrtpp.core.outcome import Outcome, StopReason
from mrtpp.core.problem import Problem, validate
from mrtpp.core.stopping import StoppingRule
from small_instances import euclidean_problem, uniform_cost_problem


def cycling_problem():
    """Two robots, eight tasks, non-metric costs: the unwarped rounds repeat every 4 rounds from round 3."""
    return uniform_cost_problem(111, n_robots=2, n_tasks=8, max_tasks=4)


# --- CBBA -------------------------------------------------------------------------------------------

def test_registry_names_the_paper_and_the_improved_profiles():
    assert registry.task_solver("cbba") is CBBASolver and not CBBASolver().settings.bid_warping
    assert registry.task_solver("cbba-warped") is CBBAWarpedSolver and CBBAWarpedSolver().settings.bid_warping


def test_unwarped_cbba_stops_at_the_first_repeat_it_sees_and_reports_the_period():
    solution = CBBASolver().solve(cycling_problem(), stop=StoppingRule(600.0), seed=0)
    info = solution.info
    assert solution.outcome == Outcome(StopReason.REPEAT, converged=False)
    assert info["cycle_rounds"] == 4 and info["repeat_round"] == info["rounds"]


def test_the_reported_cycle_is_real_the_rounds_go_on_repeating_it():
    problem = cycling_problem()
    found = CBBASolver().solve(problem, stop=StoppingRule(600.0), seed=0).info
    period, seen = found["cycle_rounds"], found["repeat_round"]
    routes = {r: CBBASolver(stop_on_repeat=False, max_rounds=r).solve(problem, stop=StoppingRule(600.0), seed=0).routes
              for r in range(seen - period, seen + 3 * period + 1)}
    assert all(routes[r] == routes[r - period] for r in range(seen, seen + 3 * period + 1))
    unstopped = CBBASolver(stop_on_repeat=False, max_rounds=2000).solve(problem, stop=StoppingRule(600.0), seed=0)
    assert unstopped.outcome == Outcome(StopReason.ITERATIONS)  # the rounds it was given: its answer stands


def test_a_round_does_not_depend_on_the_time_stamps_only_on_their_order():
    # why a repeated state (time stamps left out) proves the rounds cycle forever
    problem = cycling_problem()
    rate = math.log(problem.discount) / problem.distance_unit
    limit_m = np.asarray(problem.max_distance, dtype=np.float64)
    state = _State.empty(problem)

    def step(st, now):
        cbba_round(now, st.capacity, st.bundle, st.n_bundle, st.path, st.n_path, st.y, st.z, st.s, st.held,
                   problem.C_rt, problem.C_t, problem.C_tr, rate, False, limit_m, 1.0, np.zeros(1, np.int64))

    for now in range(1, 6):
        step(state, now)
        assert (state.s == now).all()
        shifted = _State(*(np.copy(a) for a in vars(state).values()))
        shifted.s += 1000
        step(state, now + 1)
        step(shifted, now + 1001)
        assert all(np.array_equal(a, b) for a, b in zip(state.snapshot(), shifted.snapshot()))
        state = shifted
        state.s -= 1000


def test_warped_cbba_converges_where_the_unwarped_rule_repeats():
    solution = CBBAWarpedSolver().solve(cycling_problem(), stop=StoppingRule(600.0), seed=0)
    assert solution.outcome == Outcome(StopReason.CONVERGED)
    assert validate(cycling_problem(), solution) == []


def test_unwarped_cbba_converges_on_euclidean_costs():
    problem = euclidean_problem(6, n_robots=4, n_tasks=20)
    solution = CBBASolver().solve(problem, stop=StoppingRule(600.0), seed=0)
    assert solution.outcome == Outcome(StopReason.CONVERGED) and "cycle_rounds" not in solution.info


def _job(problem, solver: str) -> Job:
    return Job(group="", instance="T8R2", trial=0, seed=0, solver_seed=0, entry=SolverEntry(solver, solver), settings={},
               config_hash="h", problem=problem, matrix_time_s=0.0, lower_bound_m=0.0, problem_hash="p",
               instance_label="T8R2")


def test_the_harness_scores_a_run_that_cannot_converge_as_a_timeout():
    config = load_config("bench")
    problem = cycling_problem()
    solution = CBBASolver().solve(problem, stop=StoppingRule(600.0), seed=0)
    outcome = SolveOutcome("returned", 0.01, solution.routes, solution.recorded_info(), ended=solution.outcome)
    row = make_row(_job(problem, "cbba"), outcome, config)
    assert row["status"] == "timeout"
    assert row["solve_time_s"] == config.time_limit_s and row["max_distance_m"] == config.penalty_m
    assert row["info"]["cycle_rounds"] == 4 and row["info"]["measured_solve_time_s"] == 0.01
    assert (row["info"]["stopped_by"], row["info"]["converged"]) == ("repeat", False)
    assert "without converging (repeat)" in row["error"]
    warped = CBBAWarpedSolver().solve(problem, stop=StoppingRule(600.0), seed=0)
    returned = SolveOutcome("returned", 0.01, warped.routes, warped.recorded_info(), ended=warped.outcome)
    scored = make_row(_job(problem, "cbba-warped"), returned, config)
    assert scored["status"] == "ok" and scored["solve_time_s"] == 0.01 and scored["max_distance_m"] < 30000


# --- MILP + LKH-3 ----------------------------------------------------------------------------------

def owners(problem, solution) -> list[int]:
    owner = [0] * problem.n_tasks
    for robot, route in enumerate(solution.routes):
        for task in route:
            owner[task] = robot
    return owner


@pytest.mark.parametrize("seed", range(3))
def test_paper_milp_takes_the_least_total_depot_distance_among_the_uncapacitated_bottleneck_optima(seed):
    problem = euclidean_problem(seed, n_robots=3, n_tasks=7, max_tasks=3)
    legs = problem.C_rt
    every = list(itertools.product(range(problem.n_robots), repeat=problem.n_tasks))
    bottleneck = {a: max(legs[r, j] for j, r in enumerate(a)) for a in every}
    optimum = min(bottleneck.values())
    chosen = min((a for a in every if bottleneck[a] == optimum), key=lambda a: sum(legs[r, j] for j, r in enumerate(a)))
    solution = MILPLKH3Solver().solve(problem, stop=StoppingRule(30.0), seed=0)
    assert owners(problem, solution) == list(chosen) == nearest_depot(problem).robot_of_task.tolist()
    highs, _ = bottleneck_milp(problem, backend="highs", time_limit_s=30.0, capacity=False)
    assert max(legs[r, j] for j, r in enumerate(highs.robot_of_task)) == pytest.approx(optimum)


def test_only_the_capacity_profile_keeps_every_robot_within_max_tasks():
    # every task is nearest to robot 0
    robots = np.array([[0.0, 0.0], [5000.0, 0.0]])
    tasks = np.array([[100.0 * k, 0.0] for k in range(1, 6)])
    C_rt = np.abs(robots[:, None, 0] - tasks[None, :, 0])
    C_t = np.abs(tasks[:, None, 0] - tasks[None, :, 0])
    problem = Problem.from_matrices("crowded", robots, tasks, C_rt, C_t, C_rt.T.copy(), max_tasks=3)
    paper = MILPLKH3Solver().solve(problem, stop=StoppingRule(30.0), seed=0)
    assert [len(r) for r in paper.routes] == [5, 0] and paper.info["capacity"] is False
    capped = MILPLKH3CapacitySolver().solve(problem, stop=StoppingRule(30.0), seed=0)
    assert sorted(len(r) for r in capped.routes) == [2, 3] and validate(problem, capped) == []
    assert registry.task_solver("milp-lkh3-capacity") is MILPLKH3CapacitySolver


# --- OR-Tools ---------------------------------------------------------------------------------------

def test_ortools_reference_costs_are_truncated_kilometres():
    problem = euclidean_problem(3, n_robots=2, n_tasks=6)
    metres, kilometres = _node_matrix(problem), _node_matrix(problem, truncated_km=True)
    T = problem.n_tasks
    assert np.array_equal(metres[:T, :T], np.rint(problem.C_t))
    assert np.array_equal(kilometres[:T, :T], np.floor(problem.C_t / 1000.0))
    assert np.array_equal(kilometres[T:, :T], np.floor(problem.C_rt / 1000.0))
    assert (kilometres[T:, T:] == 0).all()


def test_ortools_reference_mode_is_a_setting_of_the_paper_profile_only():
    assert "compat" in inspect.signature(ORToolsSolver).parameters  # what `mrtpp plan --compat` looks for
    reference = ORToolsSolver(compat="reference")
    assert reference.settings.truncated_km and not ORToolsSolver().settings.truncated_km
    problem = euclidean_problem(4, max_tasks=6, max_distance=None)
    solution = reference.solve(problem, stop=StoppingRule(30.0), seed=0)
    assert validate(problem, solution) == [] and solution.info["truncated_km"]
    with pytest.raises(InputError, match="paper profile"):
        ORToolsMinMaxSolver(compat="reference")
    with pytest.raises(InputError, match="compat"):
        ORToolsSolver(compat="released")
