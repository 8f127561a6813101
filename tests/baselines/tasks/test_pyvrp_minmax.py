"""The PyVRP baseline (``pyvrp-minmax``): its model of the problem, its min-max loop, its settings."""

import math

import numpy as np
import pytest

pytest.importorskip("pyvrp")

import pyvrp  # noqa: E402
from pyvrp.stop import MaxIterations  # noqa: E402

from mrtpp.baselines.tasks import pyvrp_minmax  # noqa: E402
from mrtpp.baselines.tasks.balanced_insertion import balanced_insertion  # noqa: E402
from mrtpp.baselines.tasks.pyvrp_minmax import (  # noqa: E402
    TOTAL_CAP, PyVRPMinMaxSolver, arc_scale, routes_of, vrp_data, with_limit)
from mrtpp.core import registry  # noqa: E402
from mrtpp.core.errors import InputError  # noqa: E402
from mrtpp.core.problem import Problem, Solution, evaluate  # noqa: E402
from mrtpp.core.stopping import StoppingRule  # noqa: E402
from small_instances import enumerated_optimum_m, non_metric_problem  # noqa: E402

REPEATABLE = {"max_iterations": 200}
UNBUDGETED = StoppingRule(30.0, math.inf)
"""With :data:`REPEATABLE`, no search budget and a limit that 200 iterations never reach: every solve ends by
its iterations, so a run repeats exactly per seed whatever the machine's load."""


def shared_depot_problem() -> Problem:
    """Three robots, 0 and 2 on one depot with equal legs, each with its own limits; asymmetric legs."""
    rng = np.random.default_rng(5)
    robots = np.array([[0.0, 0.0], [900.0, 0.0], [0.0, 0.0]])
    tasks = rng.uniform(0.0, 900.0, (8, 2))
    C_rt = np.hypot(*(robots[:, None] - tasks[None]).transpose(2, 0, 1))
    C_t = np.hypot(*(tasks[:, None] - tasks[None]).transpose(2, 0, 1)) * rng.uniform(1.0, 1.5, (8, 8))
    C_tr = C_rt.T * rng.uniform(1.0, 1.5, (8, 3))
    C_tr[:, 2] = C_tr[:, 0]
    return Problem.from_matrices("shared", robots, tasks, C_rt, C_t, C_tr, max_tasks=[2, 4, 3],
                                 max_distance=[1800.0, math.inf, 2600.0])


@pytest.mark.parametrize("seed, n_robots, n_tasks", [(0, 3, 6), (3, 3, 6), (5, 2, 6), (1, 2, 6), (33, 3, 7)])
def test_routes_are_feasible_and_optimal_on_small_non_metric_instances(seed, n_robots, n_tasks):
    # (1, 2, 6) and (33, 3, 7): the balanced start breaks a limit, so the first solve runs at the robots' own
    problem = non_metric_problem(seed, n_robots, n_tasks, 0.3, 0.3, limits=True)
    solution = PyVRPMinMaxSolver(**REPEATABLE).solve(problem, stop=UNBUDGETED, seed=0)
    evaluation = evaluate(problem, solution)
    assert evaluation.feasible, evaluation.violations
    assert evaluation.max_distance_m <= enumerated_optimum_m(problem) + 1e-6
    start_feasible = evaluate(problem, Solution(balanced_insertion(problem))).feasible
    assert (solution.info["steps"][0][0] is None) == (not start_feasible)


def test_the_model_drives_each_robot_from_and_to_its_own_depot_with_the_evaluators_lengths():
    problem = shared_depot_problem()
    model = vrp_data(problem)
    assert model.depot_of.tolist() == [0, 1, 0] and model.data.num_depots == 2
    result = pyvrp.solve(model.data, MaxIterations(300), seed=1, collect_stats=False)
    assert result.is_feasible()
    distances = evaluate(problem, Solution(routes_of(result.best, problem.n_robots))).distances_m
    for route in result.best.routes():
        robot = route.vehicle_type()
        assert route.start_depot() == route.end_depot() == model.depot_of[robot]
        assert abs(route.distance() / model.scale - distances[robot]) <= model.rounding_m


def test_each_robot_keeps_its_own_limits_on_a_shared_depot():
    problem = shared_depot_problem()
    model = vrp_data(problem)
    load = model.data.client(0).delivery[0]
    types = model.data.vehicle_types()
    assert [t.capacity[0] / load for t in types] == [2, 4, 3]
    assert 0 < 1800 * model.scale - types[0].max_distance <= model.rounding_m * model.scale
    assert 0 < 2600 * model.scale - types[2].max_distance <= model.rounding_m * model.scale
    solution = PyVRPMinMaxSolver(**REPEATABLE).solve(problem, stop=UNBUDGETED, seed=0)
    evaluation = evaluate(problem, solution)
    assert evaluation.feasible, evaluation.violations
    assert [len(route) <= cap for route, cap in zip(solution.routes, problem.max_tasks)] == [True] * 3


def test_a_lowered_limit_applies_to_every_robot_and_never_raises_its_own():
    problem = shared_depot_problem()
    model = vrp_data(problem)
    lowered = [t.max_distance for t in with_limit(model, 2000.0).vehicle_types()]
    own = [t.max_distance for t in model.data.vehicle_types()]
    assert lowered == [own[0], 2000 * model.scale, 2000 * model.scale]


def test_the_search_repeats_per_seed_and_the_result_never_worsens_the_start():
    problem = non_metric_problem(7, 3, 7, 0.3, 0.3, limits=True)
    first, again = (PyVRPMinMaxSolver(**REPEATABLE).solve(problem, stop=UNBUDGETED, seed=4) for _ in range(2))
    assert first.routes == again.routes and first.info["steps"] == again.info["steps"]
    start = evaluate(problem, Solution(balanced_insertion(problem)))
    assert not start.feasible or evaluate(problem, first).max_distance_m <= start.max_distance_m


def test_the_scale_rounds_by_at_most_half_a_millimetre_unless_the_integers_would_overflow():
    problem = non_metric_problem(0, 2, 5, 0.0, 0.0, limits=False)
    assert arc_scale(problem) == 1000
    huge = Problem.from_matrices("huge", problem.robots, problem.tasks, problem.C_rt * 1e9, problem.C_t * 1e9,
                                 problem.C_tr * 1e9, max_tasks=5, max_distance=None)
    scale = arc_scale(huge)
    largest_solution = max(huge.C_rt.max(), huge.C_t.max(), huge.C_tr.max()) * (huge.n_tasks + huge.n_robots)
    assert scale < 1000 and 10 ** round(math.log10(scale)) == scale
    assert largest_solution * scale <= TOTAL_CAP < largest_solution * scale * 10


def test_the_solver_is_registered_and_declares_its_budget():
    cls = registry.task_solver("pyvrp-minmax")
    assert cls is PyVRPMinMaxSolver and cls.anytime and cls.default_budget_s == 10.0
    with pytest.raises(InputError, match="pyvrp-minmax: solves must be at least 1"):
        PyVRPMinMaxSolver(solves=0)


def test_without_pyvrp_the_solver_says_so_in_one_line(monkeypatch):
    monkeypatch.setattr(pyvrp_minmax, "pyvrp", None)
    with pytest.raises(InputError, match=r"needs PyVRP, which is not installed: pip install -e '\.\[pyvrp\]'") as err:
        PyVRPMinMaxSolver()
    assert "\n" not in str(err.value)
