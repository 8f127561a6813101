"""Instance families: seeded draws on the built-in maps, their points, seeds and limits."""

import math

import numpy as np
import pytest

from mrtpp.core.errors import InputError
from mrtpp.sources.families import (
    DEPOT_AREAS,
    DISTANCE_RANGE,
    TASKS_RANGE,
    draw_family,
    family_names,
    family_seed,
)
from mrtpp.maps import ROBOT_RADIUS_M, PolygonMap, load_map
from mrtpp.planning.collision import CollisionModel
from mrtpp.sources.scenario import derive_seed, draw_instance

ANYWHERE = ("central-depot", "depot-areas")
"""The families that place their robots inside the task area, so run on maps without a depot area."""

CASES = [("large", family, "T150R12") for family in family_names()] + [("small", f, "T40R6") for f in ANYWHERE]


@pytest.fixture(scope="module")
def maps():
    return {name: load_map(name) for name in ("large", "small")}


def draw(pmap, family, spec, trial, **limits):
    limits = {"max_tasks": 15, "max_distance_m": 15000.0, **limits}
    return draw_family(pmap, family, spec, family_seed(pmap.name, family, spec, trial),
                       robot_radius_m=ROBOT_RADIUS_M[pmap.name], **limits)


def inside(points, area):
    xmin, ymin, xmax, ymax = area
    return bool(((points[:, 0] >= xmin) & (points[:, 0] <= xmax) & (points[:, 1] >= ymin)
                 & (points[:, 1] <= ymax)).all())


def smallest_gap(points):
    gaps = np.hypot(*(points[:, None] - points[None]).transpose(2, 0, 1))
    np.fill_diagonal(gaps, np.inf)
    return gaps.min()


@pytest.mark.parametrize("map_name, family, spec", CASES)
def test_points_are_free_separated_and_in_their_areas(maps, map_name, family, spec):
    pmap = maps[map_name]
    result = draw(pmap, family, spec, trial=0)
    instance = result.instance
    n_tasks, n_robots = (int(n) for n in spec[1:].split("R"))
    assert result.family == family
    assert instance.tasks.shape == (n_tasks, 2) and instance.robots.shape == (n_robots, 2)
    model = CollisionModel.from_map(pmap, ROBOT_RADIUS_M[map_name])
    assert model.points_free(instance.tasks).all() and model.points_free(instance.robots).all()
    assert inside(instance.tasks, pmap.task_area)
    robot_area = pmap.task_area if family in ANYWHERE else pmap.depot_area
    assert inside(instance.robots, robot_area)
    separation = 2.0 * ROBOT_RADIUS_M[map_name]
    assert smallest_gap(instance.tasks) >= separation and smallest_gap(instance.robots) >= separation
    assert result.max_tasks.shape == (n_robots,) and result.max_distance_m.shape == (n_robots,)
    assert result.max_tasks.sum() >= n_tasks


@pytest.mark.parametrize("map_name, family, spec", CASES)
def test_draws_are_seeded_and_differ_across_trials(maps, map_name, family, spec):
    pmap = maps[map_name]
    first, again, other = (draw(pmap, family, spec, trial) for trial in (0, 0, 1))
    assert np.array_equal(first.instance.tasks, again.instance.tasks)
    assert np.array_equal(first.instance.robots, again.instance.robots)
    assert np.array_equal(first.max_tasks, again.max_tasks)
    assert np.array_equal(first.max_distance_m, again.max_distance_m)
    assert not np.array_equal(first.instance.tasks, other.instance.tasks)
    assert not np.array_equal(first.instance.robots, other.instance.robots)


def test_seeds_are_paper_seeds_only_for_the_paper_family():
    assert family_seed("large", "paper", "T200R50", 3) == derive_seed("large", "T200R50", 3)
    seeds = {family_seed("large", family, "T200R50", 3) for family in family_names()}
    assert len(seeds) == len(family_names())


def test_the_paper_family_is_draw_instance_with_the_grid_limits(maps):
    pmap = maps["large"]
    seed = derive_seed("large", "T150R12", 2)
    result = draw_family(pmap, "paper", "T150R12", seed, max_tasks=15, max_distance_m=15000.0)
    reference = draw_instance(pmap, "T150R12", seed)
    assert np.array_equal(result.instance.tasks, reference.tasks)
    assert np.array_equal(result.instance.robots, reference.robots)
    assert (result.instance.name, result.instance.map_name, result.instance.seed) == (
        reference.name, reference.map_name, reference.seed)
    assert (result.max_tasks == 15).all() and (result.max_distance_m == 15000.0).all()


@pytest.mark.parametrize("family", ["few-robots", "heterogeneous", "central-depot", "depot-areas"])
def test_a_family_changes_only_its_own_part_of_the_paper_draw(maps, family):
    pmap = maps["large"]
    seed = derive_seed("large", "T150R12", 0)
    paper = draw_instance(pmap, "T150R12", seed)
    result = draw_family(pmap, family, "T150R12", seed, max_tasks=15, max_distance_m=15000.0)
    assert np.array_equal(result.instance.tasks, paper.tasks)
    assert np.array_equal(result.instance.robots, paper.robots) == (family not in ANYWHERE)


def test_few_robots_lifts_the_limits(maps):
    result = draw(maps["large"], "few-robots", "T300R5", trial=0)
    assert (result.max_tasks == 300).all() and np.isinf(result.max_distance_m).all()


def test_central_depot_robots_share_one_yard_near_the_centre(maps):
    pmap = maps["large"]
    robots = draw(pmap, "central-depot", "T150R12", trial=0).instance.robots
    xmin, ymin, xmax, ymax = pmap.task_area
    centre = np.array([(xmin + xmax) / 2, (ymin + ymax) / 2])
    assert np.hypot(*(robots - centre).T).max() < 0.05 * (xmax - xmin)
    assert np.ptp(robots, axis=0).max() < 0.02 * (xmax - xmin)


@pytest.mark.parametrize("map_name", ["large", "small"])
def test_depot_areas_deal_robots_round_robin_to_the_quadrants(maps, map_name):
    pmap = maps[map_name]
    robots = draw(pmap, "depot-areas", "T40R10", trial=0).instance.robots
    xmin, ymin, xmax, ymax = pmap.task_area
    quadrant = (robots[:, 0] > (xmin + xmax) / 2).astype(int) + 2 * (robots[:, 1] > (ymin + ymax) / 2)
    assert quadrant.tolist() == [robot % DEPOT_AREAS for robot in range(10)]


def test_clustered_tasks_lie_near_few_centres(maps):
    pmap = maps["large"]
    clustered = draw(pmap, "clustered", "T300R10", trial=0).instance.tasks
    uniform = draw(pmap, "paper", "T300R10", trial=0).instance.tasks

    def mean_nearest_neighbour(points):
        gaps = np.hypot(*(points[:, None] - points[None]).transpose(2, 0, 1))
        np.fill_diagonal(gaps, np.inf)
        return gaps.min(axis=1).mean()

    def occupied_cells(points):
        return len(np.unique(np.floor(points / 500.0), axis=0))

    assert mean_nearest_neighbour(clustered) < 0.5 * mean_nearest_neighbour(uniform)
    assert occupied_cells(clustered) < 0.5 * occupied_cells(uniform)


@pytest.mark.parametrize("trial", range(4))
def test_heterogeneous_limits_vary_in_their_ranges_and_cover_the_tasks(maps, trial):
    result = draw(maps["large"], "heterogeneous", "T150R12", trial=trial)
    assert result.max_tasks.sum() >= 150
    assert (result.max_tasks >= round(TASKS_RANGE[0] * 15)).all()
    assert (result.max_tasks <= round(TASKS_RANGE[1] * 15)).all()
    assert len(set(result.max_tasks.tolist())) > 1 and len(set(result.max_distance_m.tolist())) > 1
    low_m, high_m = (factor * 15000.0 for factor in DISTANCE_RANGE)
    assert (result.max_distance_m >= math.floor(low_m)).all() and (result.max_distance_m <= math.ceil(high_m)).all()


def test_heterogeneous_capacities_are_raised_to_cover_a_tight_instance(maps):
    n_robots = 20
    n_tasks = round(TASKS_RANGE[1] * 15) * n_robots - 10
    result = draw(maps["large"], "heterogeneous", f"T{n_tasks}R{n_robots}", trial=0)
    assert result.max_tasks.sum() >= n_tasks
    assert result.max_tasks.max() <= round(TASKS_RANGE[1] * 15)


def test_heterogeneous_without_distance_limit_keeps_none(maps):
    result = draw(maps["large"], "heterogeneous", "T60R6", trial=0, max_distance_m=None)
    assert np.isinf(result.max_distance_m).all()


def test_heterogeneous_capacities_that_cannot_cover_the_tasks_are_an_input_error(maps):
    with pytest.raises(InputError, match="family 'heterogeneous' T500R10: 10 robots of at most 25 tasks"):
        draw(maps["large"], "heterogeneous", "T500R10", trial=0)


def test_an_unknown_family_is_an_input_error(maps):
    with pytest.raises(InputError, match="instance family 'uniform': unknown \\(known: paper, few-robots"):
        draw(maps["large"], "uniform", "T10R2", trial=0)
    with pytest.raises(InputError, match="instance family 'uniform': unknown"):
        family_seed("large", "uniform", "T10R2", 0)


@pytest.mark.parametrize("family", sorted(set(family_names()) - set(ANYWHERE)))
def test_a_family_that_needs_a_depot_area_names_the_map(maps, family):
    with pytest.raises(InputError, match=f"built-in small: family '{family}' draws robots in the map's depot_area"):
        draw(maps["small"], family, "T10R2", trial=0)


@pytest.mark.parametrize("limits, item", [({"max_tasks": 0}, "max_tasks"), ({"max_tasks": 2.5}, "max_tasks"),
                                          ({"max_distance_m": -1.0}, "max_distance_m")])
def test_bad_grid_limits_are_input_errors(maps, limits, item):
    with pytest.raises(InputError, match=f"family 'paper': {item}: expected"):
        draw(maps["large"], "paper", "T10R2", trial=0, **limits)


def test_a_crowded_map_is_an_input_error():
    tiny = PolygonMap("tiny", (0.0, 0.0, 20.0, 20.0), (), (0.0, 0.0, 20.0, 20.0), None, "tiny")
    with pytest.raises(InputError, match="tiny: family 'central-depot': could not place 50 tasks 5 m apart"):
        draw_family(tiny, "central-depot", "T50R1", 0, max_tasks=50, max_distance_m=None)
