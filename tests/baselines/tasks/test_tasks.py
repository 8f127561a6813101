"""The task baselines of Table I: OR-Tools, LKH-3, MILP + LKH-3 and CBBA, paper and min-max profiles.

The generic checks run on every solver the registry has from ``mrtpp.baselines.tasks``.
"""

import functools
import itertools
import math

import numpy as np
import pytest

from mrtpp.baselines.tasks import lkh3
from mrtpp.baselines.tasks.cbba import CBBASolver, CBBAWarpedSolver
from mrtpp.baselines.tasks.lkh3 import LKH3MinMaxSolver, LKH3Solver
from mrtpp.baselines.tasks.milp_lkh3 import (MILPLKH3CapacitySolver, MILPLKH3Solver, bottleneck_milp, bottleneck_threshold,
                                       order_routes)
from mrtpp.baselines.tasks.ortools_routing import ORToolsMinMaxSolver, ORToolsSolver
from mrtpp.core import registry
from mrtpp.core.bounds import lower_bound_m
from mrtpp.core.outcome import Outcome, StopReason
from mrtpp.core.problem import Problem, Solution, evaluate, load_problem, validate
from mrtpp.core.solver import declared
from mrtpp.core.stopping import StoppingRule

from small_instances import euclidean_problem, uniform_cost_problem

BASELINES = sorted(name for name, target in registry.TASK_SOLVERS.items() if target.startswith("mrtpp.baselines.tasks."))
SETTINGS = {"lkh3": {"max_trials": 200}}
BUDGETS = {"lkh3-minmax": 1.5}
"""Settings and search budgets that keep these tests short; any other anytime search gets a 1 s budget."""
VARIANTS = {"milp-lkh3-milp": ("milp-lkh3", {"formulation": "milp", "capacity": True})}
"""Test-only columns: a registered solver with other settings."""


def make_solver(name: str):
    registered, settings = VARIANTS.get(name, (name, SETTINGS.get(name, {})))
    return registry.task_solver(registered)(**settings)


SOLVERS = {name: functools.partial(make_solver, name) for name in BASELINES + sorted(VARIANTS)}


def run(name: str, problem: Problem, limit_s: float, seed: int = 0) -> Solution:
    """``name``'s solution under a ``limit_s`` failure limit and the test budget of an anytime search."""
    solver = SOLVERS[name]()
    budget_s = BUDGETS.get(name, 1.0) if declared(solver, "anytime") else None
    return solver.solve(problem, stop=StoppingRule(limit_s, budget_s), seed=seed)
MINMAX = tuple(name for name in BASELINES if name.endswith("-minmax"))


def structural(violations: list[str]) -> list[str]:
    """Violations other than the distance limit (which the paper profiles do not model)."""
    return [v for v in violations if "over max_distance" not in v]


def modelled(name: str, violations: list[str]) -> list[str]:
    """Violations of the limits the solver models (the ``milp-lkh3`` paper profile has no capacity row)."""
    return [v for v in violations if not (name == "milp-lkh3" and "more than max_tasks" in v)]


@pytest.mark.parametrize("name", sorted(SOLVERS))
@pytest.mark.parametrize("seed", [1, 2])
def test_every_solver_returns_a_valid_solution_on_small_problems(name, seed):
    problem = euclidean_problem(seed, max_tasks=6, max_distance=None)
    solution = run(name, problem, 30.0, seed)
    assert isinstance(solution, Solution)
    assert modelled(name, validate(problem, solution)) == []


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_every_solver_handles_a_single_robot(name):
    # LKH-3 returns no tour for a one-vehicle ADCVRP: the transform adds an idle vehicle
    problem = euclidean_problem(5, n_robots=1, n_tasks=5, max_tasks=5, max_distance=None)
    solution = run(name, problem, 30.0, 0)
    assert validate(problem, solution) == []


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_every_solver_is_valid_on_t30r5(name, test_data):
    problem = load_problem(test_data / "auction/T30R5-s2-exact.json")
    solution = run(name, problem, 60.0, 0)
    evaluation = evaluate(problem, solution)
    assert modelled(name, structural(evaluation.violations)) == []
    assert evaluation.max_distance_m >= lower_bound_m(problem)
    if name in MINMAX:
        assert evaluation.feasible


def test_minmax_profiles_beat_the_total_distance_profiles_on_t30r5(test_data):
    problem = load_problem(test_data / "auction/T30R5-s2-exact.json")
    largest = {name: evaluate(problem, run(name, problem, 60.0, 0)).max_distance_m
               for name in ("ortools", "ortools-minmax", "lkh3", "lkh3-minmax")}
    assert largest["ortools-minmax"] < largest["ortools"]
    assert largest["lkh3-minmax"] < largest["lkh3"]


def test_per_robot_limits_are_kept_by_every_solver_that_models_them():
    problem = euclidean_problem(3, n_robots=3, n_tasks=10, max_tasks=[2, 4, 6], max_distance=None)
    for name in ("ortools", "ortools-minmax", "lkh3", "lkh3-minmax", "milp-lkh3-capacity", "milp-lkh3-milp", "cbba"):
        solution = run(name, problem, 30.0, 0)
        assert validate(problem, solution) == [], name


# --- stopping rules -------------------------------------------------------------------------------

def test_ortools_minmax_without_budget_searches_until_the_time_limit():
    problem = euclidean_problem(4)
    solution = ORToolsMinMaxSolver().solve(problem, stop=StoppingRule(2.0, math.inf), seed=0)
    assert solution.outcome.stopped_by is StopReason.TIME_LIMIT
    assert solution.info["search_limit_s"] <= 1.8
    assert validate(problem, solution) == []


def test_ortools_paper_profile_stops_at_its_solution_limit():
    solution = ORToolsSolver().solve(euclidean_problem(4), stop=StoppingRule(60.0), seed=0)
    assert solution.outcome.stopped_by is StopReason.SEARCH_END
    assert solution.info["solution_limit"] == 100


def test_lkh3_minmax_without_budget_stops_at_the_time_limit():
    problem = euclidean_problem(5, n_tasks=15)
    solution = LKH3MinMaxSolver().solve(problem, stop=StoppingRule(2.0, math.inf), seed=0)
    assert solution.outcome.stopped_by in (StopReason.TIME_LIMIT, StopReason.LOWER_BOUND)
    assert validate(problem, solution) == []


def test_cbba_records_why_it_stopped():
    problem = euclidean_problem(6, n_robots=4, n_tasks=20)
    converged = CBBASolver().solve(problem, stop=StoppingRule(60.0), seed=0)
    assert converged.outcome == Outcome(StopReason.CONVERGED)
    capped = CBBASolver(max_rounds=1).solve(problem, stop=StoppingRule(60.0), seed=0)
    assert capped.outcome == Outcome(StopReason.ITERATIONS) and capped.info["rounds"] == 1  # its answer stands
    timed = CBBASolver().solve(problem, stop=StoppingRule(1e-6), seed=0)
    assert timed.outcome == Outcome(StopReason.TIME_LIMIT, converged=False)


# --- LKH-3 transform --------------------------------------------------------------------------------

def test_adcvrp_offsets_make_every_other_return_matching_break_the_distance_limit():
    problem = euclidean_problem(7, n_robots=4, n_tasks=6, max_tasks=3, max_distance=[9000.0, 12000.0, 15000.0, 8000.0])
    graph = lkh3.adcvrp_graph(problem, problem.max_distance)
    R, T = problem.n_robots, problem.n_tasks
    start_arc = graph.weights[0, 1:1 + R]
    return_arc = graph.weights[1 + R + T:, 0]
    for matching in itertools.permutations(range(R)):
        spare = [graph.distance - start_arc[i] - return_arc[q] for i, q in enumerate(matching)]
        if matching == tuple(range(R)):
            # each robot keeps its own limit, less 0.5 m per leg for rounding
            expected = np.floor(problem.max_distance - 0.5 * (3 + 1))
            assert spare == expected.astype(int).tolist()
        else:
            assert min(spare) < 0


def test_adcvrp_start_demands_give_each_robot_its_own_capacity():
    problem = euclidean_problem(8, max_tasks=[2, 5, 6])
    graph = lkh3.adcvrp_graph(problem, problem.max_distance)
    assert graph.capacity == 6
    assert graph.demands[1:4].tolist() == [4, 1, 0]
    assert graph.demands[4:4 + problem.n_tasks].tolist() == [1] * problem.n_tasks


def test_lkh3_tours_return_every_route_to_its_own_depot(test_data):
    problem = load_problem(test_data / "auction/T30R5-s2-exact.json")
    solution = LKH3Solver(max_trials=100, own_depot=True).solve(problem, stop=StoppingRule(60.0), seed=3)
    assert solution.info["wrong_returns"] == 0 and solution.info["unattached_tasks"] == 0
    assert solution.info["lkh"].startswith(("elkai", "LKH executable"))


@pytest.mark.parametrize("n_robots", [1, 4])
def test_greedy_start_tour_keeps_depots_and_capacities(n_robots):
    problem = euclidean_problem(13, n_robots=n_robots, n_tasks=9, max_tasks=[9, 2, 3, 4][:n_robots])
    graph = lkh3.adcvrp_graph(problem, problem.max_distance)
    tour = lkh3.greedy_tour(problem, graph.vehicles)
    assert sorted(tour) == list(range(1, len(graph.weights) + graph.vehicles))
    read = lkh3.routes_from_tour(list(tour), problem.n_robots, problem.n_tasks, graph.vehicles)
    assert read.wrong_returns == 0 and read.unattached == 0
    assert structural(validate(problem, Solution(read.routes))) == []


def test_routes_from_tour_reads_starts_tasks_and_returns():
    # R = 2, T = 3: depot 1, starts 2-3, tasks 4-6, returns 7-8, second depot copy numbered 9
    tour = [1, 3, 5, 4, 8, 9, 2, 6, 8]
    read = lkh3.routes_from_tour(tour, 2, 3)
    assert read.routes == [[2], [1, 0]]
    assert read.wrong_returns == 1 and read.unattached == 0


# --- MILP + LKH-3 -----------------------------------------------------------------------------------

def brute_force_bottleneck(problem: Problem) -> float:
    best = math.inf
    for robots in itertools.product(range(problem.n_robots), repeat=problem.n_tasks):
        counts = np.bincount(robots, minlength=problem.n_robots)
        if (counts <= problem.max_tasks).all():
            best = min(best, max(problem.C_rt[r, j] for j, r in enumerate(robots)))
    return best


def bottleneck_of(problem: Problem, robot_of_task: np.ndarray) -> float:
    return float(problem.C_rt[robot_of_task, np.arange(problem.n_tasks)].max())


@pytest.mark.parametrize("seed", range(4))
def test_milp_and_threshold_find_the_proven_bottleneck_optimum(seed):
    problem = euclidean_problem(seed, n_robots=3, n_tasks=7, max_tasks=3)
    optimum = brute_force_bottleneck(problem)
    milp, skipped = bottleneck_milp(problem, backend="auto", time_limit_s=30.0)
    assert milp.status == "optimal" and milp.mip_gap == pytest.approx(0.0, abs=1e-9)
    assert bottleneck_of(problem, milp.robot_of_task) == pytest.approx(optimum)
    threshold = bottleneck_threshold(problem)
    assert bottleneck_of(problem, threshold.robot_of_task) == optimum
    for assignment in (milp, threshold):
        assert (np.bincount(assignment.robot_of_task, minlength=3) <= 3).all()


def test_milp_capacity_row_changes_the_optimum_when_it_binds():
    # both tasks are nearest to robot 0; with capacity 1 one of them must go to robot 1
    problem = Problem.from_matrices("cap", [[0, 0], [10, 0]], [[1, 0], [2, 0]],
                                    [[1.0, 2.0], [9.0, 8.0]], [[0.0, 1.0], [1.0, 0.0]], [[1.0, 9.0], [2.0, 8.0]],
                                    max_tasks=1)
    assignment, _ = bottleneck_milp(problem, backend="highs", time_limit_s=10.0)
    assert sorted(assignment.robot_of_task.tolist()) == [0, 1]
    assert bottleneck_of(problem, assignment.robot_of_task) == 8.0


def test_milp_lkh3_records_backend_and_gap():
    solution = MILPLKH3Solver(formulation="milp").solve(euclidean_problem(9), stop=StoppingRule(30.0), seed=0)
    assert solution.info["milp_backend"].startswith(("HiGHS", "gurobipy"))
    assert solution.info["mip_gap"] == pytest.approx(0.0, abs=1e-9)
    assert solution.info["status"] == "optimal"


def test_milp_rejects_an_unknown_backend():
    with pytest.raises(ValueError, match="unknown MILP backend"):
        bottleneck_milp(euclidean_problem(1), backend="cplex", time_limit_s=1.0)


def test_lkh3_orders_each_robot_optimally_and_in_the_right_direction():
    rng = np.random.default_rng(11)
    T = 6
    problem = Problem.from_matrices("asym", [[0, 0]], rng.uniform(0, 10, (T, 2)), rng.uniform(100, 1000, (1, T)),
                                    rng.uniform(100, 1000, (T, T)), rng.uniform(100, 1000, (T, 1)), max_tasks=T)
    route = order_routes(problem, np.zeros(T, dtype=np.int64), seed=0, runs=1, timeout_s=30.0)[0]
    best = min(evaluate(problem, Solution([list(order)])).max_distance_m for order in itertools.permutations(range(T)))
    assert sorted(route) == list(range(T))
    # LKH works in integer metres: the optimum may differ by the rounding of 7 legs
    assert evaluate(problem, Solution([route])).max_distance_m <= best + 3.5


# --- CBBA -------------------------------------------------------------------------------------------

def greedy_insertion_path(problem: Problem, robot: int) -> list[int]:
    """Single-robot CBBA is sequential greedy insertion on the discounted path score."""

    def score(path: list[int]) -> float:
        total, travelled, here = 0.0, 0.0, None
        for task in path:
            travelled += problem.C_rt[robot, task] if here is None else problem.C_t[here, task]
            total += problem.discount ** (travelled / problem.distance_unit)
            here = task
        return total

    path: list[int] = []
    while len(path) < problem.max_tasks[robot]:
        # best gain first, then the lower task id, then the earlier position (the kernel's tie order)
        candidates = [(score(path[:n] + [j] + path[n:]) - score(path), -j, -n)
                      for j in range(problem.n_tasks) if j not in path for n in range(len(path) + 1)]
        if not candidates:
            break
        _, minus_task, minus_position = max(candidates)
        path.insert(-minus_position, -minus_task)
    return path


def test_cbba_single_robot_is_greedy_insertion():
    problem = euclidean_problem(12, n_robots=1, n_tasks=8, max_tasks=8)
    solution = CBBASolver().solve(problem, stop=StoppingRule(30.0), seed=0)
    assert solution.routes[0] == greedy_insertion_path(problem, 0)


@pytest.mark.parametrize("seed", range(3))
def test_cbba_converges_to_a_conflict_free_assignment(seed):
    problem = euclidean_problem(seed, n_robots=5, n_tasks=20, max_tasks=5)
    solution = CBBASolver().solve(problem, stop=StoppingRule(30.0), seed=0)
    assert solution.outcome.stopped_by is StopReason.CONVERGED
    assert validate(problem, solution) == []


def test_cbba_unwarped_bids_cycle_on_non_metric_costs_and_warped_bids_converge():
    problem = uniform_cost_problem(111, n_robots=2, n_tasks=8, max_tasks=4)
    C_t = problem.C_t
    assert (C_t[:, :, None] + C_t[None, :, :] < C_t[:, None, :]).any()  # a detour through a task is shorter
    unwarped = [CBBASolver(stop_on_repeat=False, max_rounds=rounds).solve(problem, stop=StoppingRule(60.0), seed=0)
                for rounds in range(1, 17)]
    routes = [solution.routes for solution in unwarped]
    # from round 3 on the paths repeat every 4 rounds, without ever settling
    assert all(routes[r] == routes[r + 4] for r in range(2, 12))
    assert all(routes[r] != routes[r + 1] for r in range(2, 15))
    endless = CBBASolver(stop_on_repeat=False, max_rounds=500).solve(problem, stop=StoppingRule(60.0), seed=0)
    assert endless.outcome.stopped_by is StopReason.ITERATIONS  # 500 rounds without converging
    warped = CBBAWarpedSolver().solve(problem, stop=StoppingRule(60.0), seed=0)
    assert warped.outcome.stopped_by is StopReason.CONVERGED and warped.info["warped_bids"] > 0
    assert warped.info["unassigned_tasks"] == [] and warped.info["contested_tasks"] == []
    assert validate(problem, warped) == []


def test_cbba_converges_to_a_full_assignment_on_random_non_metric_costs():
    unwarped_cycles = 0
    for seed in range(40):
        problem = uniform_cost_problem(seed, n_robots=3, n_tasks=10, max_tasks=4)
        solution = CBBAWarpedSolver().solve(problem, stop=StoppingRule(60.0), seed=0)
        assert solution.outcome.stopped_by is StopReason.CONVERGED, seed
        assert validate(problem, solution) == [], seed
        unwarped = CBBASolver(max_rounds=200).solve(problem, stop=StoppingRule(60.0), seed=0)
        unwarped_cycles += unwarped.outcome.stopped_by is not StopReason.CONVERGED
    assert unwarped_cycles > 0  # the sample holds instances the unwarped rule never settles


@pytest.mark.parametrize("fixture", ["T30R5-s2-exact", "paper-example-T100R10-ovs"])
def test_cbba_converges_to_a_full_assignment_on_the_fixtures(fixture, auction_fixture):
    problem = load_problem(auction_fixture(fixture))
    solution = CBBASolver().solve(problem, stop=StoppingRule(60.0), seed=0)
    assert solution.outcome == Outcome(StopReason.CONVERGED)
    assert solution.info["unassigned_tasks"] == [] and solution.info["contested_tasks"] == []
    assert structural(validate(problem, solution)) == []
    assert max(len(route) for route in solution.routes) <= problem.max_tasks.max()


def test_cbba_warping_leaves_the_routes_of_exact_shortest_paths_alone(test_data):
    problem = load_problem(test_data / "auction/T30R5-s2-exact.json")
    warped = CBBAWarpedSolver().solve(problem, stop=StoppingRule(60.0), seed=0)
    unwarped = CBBASolver().solve(problem, stop=StoppingRule(60.0), seed=0)
    assert warped.info["warped_bids"] == 0
    assert warped.routes == unwarped.routes


def test_cbba_reports_a_task_no_robot_can_bid_on_and_leaves_it_out():
    problem = euclidean_problem(14, n_robots=3, n_tasks=8, max_tasks=4, max_distance=None)
    far = 5
    C_rt, C_t, C_tr = problem.C_rt.copy(), problem.C_t.copy(), problem.C_tr.copy()
    C_rt[:, far] = C_t[:, far] = 1e8  # 100 000 km away: discount ** 100 000 underflows to 0
    C_t[far, far] = 0.0
    unreachable = Problem.from_matrices("far", problem.robots, problem.tasks, C_rt, C_t, C_tr, max_tasks=4,
                                        max_distance=None)
    solution = CBBASolver().solve(unreachable, stop=StoppingRule(60.0), seed=0)
    assert solution.outcome.stopped_by is StopReason.CONVERGED
    assert solution.info["unassigned_tasks"] == [far]
    assert validate(unreachable, solution) == [f"task {far} is not visited"]


def test_milp_runs_on_gurobi_when_its_licence_admits_the_model_and_falls_back_otherwise():
    pytest.importorskip("gurobipy")
    small = euclidean_problem(4, n_robots=3, n_tasks=8, max_tasks=4, max_distance=None)
    on_gurobi = MILPLKH3CapacitySolver(formulation="milp").solve(small, stop=StoppingRule(60.0), seed=0)
    on_highs = MILPLKH3CapacitySolver(formulation="milp", backend="highs").solve(small, stop=StoppingRule(60.0), seed=0)
    assert on_gurobi.info["milp_backend"].startswith("gurobipy") and on_gurobi.info["gurobi_skipped"] is None
    assert on_gurobi.info["mip_gap"] == pytest.approx(0.0, abs=1e-9)
    assert bottleneck_of(small, robot_of(small, on_gurobi)) == pytest.approx(
        bottleneck_of(small, robot_of(small, on_highs)))
    large = euclidean_problem(5, n_robots=20, n_tasks=120, max_tasks=15, max_distance=None)  # 2400 binaries
    fallback = MILPLKH3CapacitySolver(formulation="milp").solve(large, stop=StoppingRule(60.0), seed=0)
    assert fallback.info["milp_backend"].startswith("HiGHS")
    assert fallback.info["gurobi_skipped"].startswith("gurobipy refused")


def robot_of(problem: Problem, solution: Solution) -> np.ndarray:
    """Which robot each task went to."""
    owner = np.empty(problem.n_tasks, dtype=np.int64)
    for robot, route in enumerate(solution.routes):
        owner[route] = robot
    return owner


def test_lkh3_paper_profile_can_start_from_the_greedy_tour(test_data):
    problem = load_problem(test_data / "auction/T30R5-s2-exact.json")
    solution = LKH3Solver(max_trials=50, greedy_start=True).solve(problem, stop=StoppingRule(60.0), seed=0)
    assert solution.info["greedy_start"] is True
    assert evaluate(problem, solution).complete


def test_cbba_applies_the_auctions_over_limit_rule_by_default():
    # robot 0 reaches the third task first, but only past its 5 m limit; robot 1 (limit 10 m) is in reach
    robots = np.array([[0.0, 0.0], [7.0, 0.0]])
    tasks = np.array([[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    C_rt = np.abs(robots[:, None, 0] - tasks[None, :, 0])
    C_t = np.abs(tasks[:, None, 0] - tasks[None, :, 0])
    problem = Problem.from_matrices("over-limit", robots, tasks, C_rt, C_t, C_rt.T.copy(), max_tasks=3,
                                    max_distance=np.array([5.0, 10.0]), distance_unit=1.0)
    ruled = CBBASolver().solve(problem, stop=StoppingRule(60.0), seed=0)
    released = CBBASolver(over_limit_discount=False).solve(problem, stop=StoppingRule(60.0), seed=0)
    assert ruled.routes == [[0, 1], [2]] and evaluate(problem, ruled).feasible
    assert released.routes == [[0, 1, 2], []] and not evaluate(problem, released).feasible


def test_balanced_insertion_places_every_task_once_within_the_limits(test_data):
    from mrtpp.baselines.tasks.balanced_insertion import balanced_insertion

    for name in ("T30R5-s2-exact", "T200R20-s1-exact"):
        problem = load_problem(test_data / f"auction/{name}.json")
        routes = balanced_insertion(problem)
        assert sorted(itertools.chain.from_iterable(routes)) == list(range(problem.n_tasks))
        evaluation = evaluate(problem, Solution(routes))
        assert structural(evaluation.violations) == []
        assert evaluation.max_distance_m < 1.02 * lower_bound_m(problem)


def test_ortools_minmax_starts_from_its_own_balanced_insertion():
    problem = euclidean_problem(3, n_robots=4, n_tasks=30, max_tasks=10)
    solution = ORToolsMinMaxSolver().solve(problem, stop=StoppingRule(30.0, 0.5), seed=0)
    assert solution.info["start_read"] and solution.info["first_solution"] == "BALANCED_INSERTION"
    assert evaluate(problem, solution).feasible


def test_ortools_distance_transit_reads_the_node_matrix_at_every_routing_index():
    from ortools.constraint_solver import pywrapcp

    from mrtpp.baselines.tasks.ortools_routing import _node_matrix, _python_transit

    problem = euclidean_problem(5, n_robots=3, n_tasks=7, max_tasks=4)
    T, R = problem.n_tasks, problem.n_robots
    depots = [T + robot for robot in range(R)]
    manager = pywrapcp.RoutingIndexManager(T + R, R, depots, depots)
    routing = pywrapcp.RoutingModel(manager)
    cost = _node_matrix(problem)
    transit = _python_transit(manager, routing, cost.tolist())
    indices = range(routing.Size() + R)  # every vehicle's end has an index of its own past Size()
    assert len(indices) > T + R
    for i, j in itertools.product(indices, indices):
        assert transit(i, j) == cost[manager.IndexToNode(i), manager.IndexToNode(j)]
