"""``mrtpp neural-astar timing``'s experiment: where a Neural A* query's time goes, on Fig. 3's first pairs."""

import pytest

from mrtpp.core.errors import InputError
from mrtpp.experiments.neural_astar import time_neural_astar


def test_the_timing_splits_each_query_into_encoder_and_search():
    run = time_neural_astar("small", queries=3, full_repeats=1)
    assert run.env == "small" and run.queries == 3 and run.cells == (128, 128)
    assert run.paths == 3 and run.mean_length_m > 0 and run.mean_expansions > 0
    assert 0 < run.encoder_ms <= run.query_ms
    assert run.search_ms > 0
    assert run.full_grid_ms > 0 and run.build_s > 0


def test_an_unknown_env_is_bad_input_naming_the_known_ones():
    with pytest.raises(InputError, match="no env 'nope'.*known: small, medium, large"):
        time_neural_astar("nope", queries=1)
