"""Instance specs and seeded instance drawing."""

import numpy as np
import pytest

from mrtpp.core.errors import InputError
from mrtpp.maps import PolygonMap, load_map
from mrtpp.planning.collision import CollisionModel
from mrtpp.sources.scenario import derive_seed, draw_instance, parse_spec


def test_parse_spec():
    spec = parse_spec("T200R50")
    assert (spec.n_tasks, spec.n_robots, spec.name) == (200, 50, "T200R50")


@pytest.mark.parametrize("text", ["T0R5", "T5R0", "banana", "T10", "R5T10", "T-1R2", ""])
def test_bad_specs_are_input_errors(text):
    with pytest.raises(InputError, match="instance spec"):
        parse_spec(text)


def test_derive_seed_is_stable_and_distinct():
    assert derive_seed("large", "T200R50", 0) == derive_seed("large", "T200R50", 0)
    seeds = {derive_seed(m, s, t) for m in ("large", "medium") for s in ("T200R50", "T100R50") for t in range(5)}
    assert len(seeds) == 20


def test_instances_are_seeded_free_and_in_their_areas():
    pmap = load_map("large")
    first = draw_instance(pmap, "T120R15", seed=3)
    again = draw_instance(pmap, "T120R15", seed=3)
    other = draw_instance(pmap, "T120R15", seed=4)
    assert np.array_equal(first.tasks, again.tasks) and np.array_equal(first.robots, again.robots)
    assert not np.array_equal(first.tasks, other.tasks)
    assert first.tasks.shape == (120, 2) and first.robots.shape == (15, 2)
    model = CollisionModel.from_map(pmap)
    assert model.points_free(first.tasks).all() and model.points_free(first.robots).all()
    for points, (xmin, ymin, xmax, ymax) in ((first.tasks, pmap.task_area), (first.robots, pmap.depot_area)):
        assert (points[:, 0] >= xmin).all() and (points[:, 0] <= xmax).all()
        assert (points[:, 1] >= ymin).all() and (points[:, 1] <= ymax).all()
    gaps = np.hypot(*(first.tasks[:, None] - first.tasks[None]).transpose(2, 0, 1))
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() >= 5.0


def test_too_many_points_is_a_clear_error():
    tiny = PolygonMap("tiny", (0.0, 0.0, 30.0, 20.0), (), (0.0, 0.0, 20.0, 20.0), (25.0, 0.0, 30.0, 20.0), "tiny")
    with pytest.raises(InputError, match="tiny: could not place 50 tasks 5 m apart"):
        draw_instance(tiny, "T50R1", seed=0, max_draws=20)


def test_a_map_without_depot_area_cannot_host_robots():
    with pytest.raises(InputError, match="no depot_area"):
        draw_instance(load_map("small"), "T5R1", seed=0)
