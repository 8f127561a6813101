"""Content keys: one digest definition, pinned, since stored run keys and caches depend on it."""

from mrtpp.harness.config import load_config
from mrtpp.core.digests import json_digest


def test_the_digest_is_sha256_of_sorted_json_cut_to_sixteen_hex_digits():
    assert json_digest({"b": [1.5, 2], "a": "x"}) == "a45c2f97dacf5838"
    assert json_digest({"a": "x", "b": [1.5, 2]}) == json_digest({"b": [1.5, 2], "a": "x"})
    assert len(json_digest([1], length=24)) == 24


def test_a_grid_keeps_the_identity_and_run_keys_its_stored_runs_carry():
    config = load_config("table1")
    # the identity stored with results/table1/runs.sqlite's grid, and the key hash of its auction runs
    assert config.identity() == IDENTITY and config.config_hash(_auction(config)) == AUCTION_HASH


IDENTITY, AUCTION_HASH = "f974111f070eaa55", "d52982a8895eea0f"


def _auction(config):
    return next(entry for entry in config.solvers if entry.label == "auction")
