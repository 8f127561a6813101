"""Neural A* (mrtpp/baselines/paths/neural_astar/planner.py, mrtpp/baselines/paths/neural_astar/): weights, encoder, search, Fig. 3 columns."""

import pickle
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from repo_paths import TEST_DATA

from mrtpp.baselines.paths.astar import AStarPlanner, AStarSearch
from mrtpp.baselines.paths.grid_search import SQRT2
from mrtpp.baselines.paths.neural_astar.planner import NeuralAStarPlanner, NeuralAStarSearch
from mrtpp.core import registry
from mrtpp.experiments.paths import draw_pairs, summarise_paths
from mrtpp.core.errors import InputError
from mrtpp.maps import load_map
from mrtpp.baselines.paths.neural_astar.checkpoint import read_checkpoint
from mrtpp.baselines.paths.neural_astar.encoder import CNNEncoder
from mrtpp.baselines.paths.neural_astar.weights import PRETRAINED, builtin_weights, convert_checkpoint, load_weights
from mrtpp.planning.check import ShapelyCollisionCheck

DATA = TEST_DATA / "neural_astar"
CHECKPOINT = "models/neural-astar/mazes_032_moore_c8.ckpt"


@pytest.fixture(scope="module")
def small():
    """The built-in small map at its Fig. 3 settings, with 12 seeded pairs and their optimum."""
    pmap = load_map("small")
    exact = registry.path_planner("exact")(pmap, robot_radius_m=0.25)
    starts, goals, optimum = draw_pairs(pmap, exact.model, exact, 12, 0, "small")
    return pmap, starts, goals, optimum


@pytest.fixture(scope="module")
def planner(small):
    return NeuralAStarPlanner(small[0], robot_radius_m=0.25, resolution_m=0.25)


def test_encoder_reproduces_the_checkpoints_pytorch_outputs():
    reference = np.load(DATA / "reference.npz")
    encoder = CNNEncoder(builtin_weights(PRETRAINED))
    x = encoder.inputs(reference["free"], tuple(reference["start"]), tuple(reference["goal"]))
    np.testing.assert_allclose(encoder.encode(x), reference["costs"], atol=2e-6)
    # any window alone, at the grid's edges and inside, is exact too
    for rows, cols in (((0, 11), (0, 9)), ((28, 37), (44, 53)), ((10, 20), (20, 41))):
        np.testing.assert_allclose(encoder.encode_region(x, rows, cols),
                                   reference["costs"][rows[0]:rows[1], cols[0]:cols[1]], atol=2e-6)


def test_convert_reproduces_the_shipped_archive(shared_dir, tmp_path):
    written = convert_checkpoint(shared_dir / CHECKPOINT, tmp_path / "w.npz")
    ours, shipped = load_weights(written), load_weights(builtin_weights(PRETRAINED))
    assert sorted(ours) == sorted(shipped)
    for key in ours:
        if ours[key].dtype.kind == "f":
            np.testing.assert_array_equal(ours[key], shipped[key])


def _zip_with_pickle(path: Path, payload: bytes) -> Path:
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("archive/data.pkl", payload)
    return path


def test_checkpoint_reader_runs_no_code_from_the_file(tmp_path):
    marker = tmp_path / "ran"

    class Evil:
        def __reduce__(self):
            import os

            return os.system, (f"touch {marker}",)

    path = _zip_with_pickle(tmp_path / "evil.ckpt", pickle.dumps({"state_dict": Evil()}, protocol=2))
    with pytest.raises(InputError, match=r"evil\.ckpt: refuses to load '(posix|os)\.system'"):
        read_checkpoint(path)
    assert not marker.exists()
    with pytest.raises(InputError, match="not a PyTorch zip checkpoint"):
        read_checkpoint(_write(tmp_path / "plain.ckpt", b"not a zip"))


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def test_checkpoint_reader_matches_torch_on_strided_tensors(tmp_path):
    import torch

    base = torch.arange(24, dtype=torch.float32).reshape(4, 6)
    state = {"view": base[:, 1:4].t(), "offset": base[2], "count": torch.tensor(7), "int": base.long()}
    torch.save({"state_dict": state, "epoch": 3}, tmp_path / "t.ckpt")
    read = read_checkpoint(tmp_path / "t.ckpt")
    assert read["epoch"] == 3
    for key, value in state.items():
        np.testing.assert_array_equal(read["state_dict"][key], value.numpy())
        assert read["state_dict"][key].dtype == value.numpy().dtype


def test_flat_costs_make_the_search_plain_astar(small):
    pmap, starts, goals, _ = small
    grid_planner = AStarPlanner(pmap, robot_radius_m=0.25, resolution_m=0.25)
    grid = grid_planner.grid
    astar = AStarSearch(grid.free, grid.nx, grid.ny)
    flat = NeuralAStarSearch(grid.free, grid.nx, grid.ny, g_ratio=0.5, diagonal_step=SQRT2, tie_break=0.0)
    for start, goal in zip(starts, goals):
        s, g = grid.attach(start, grid_planner.model), grid.attach(goal, grid_planner.model)
        a_chain, a_cost = astar.search(s, g)
        n_chain, n_cost = flat.search(s, g)
        assert flat.expansions == astar.expansions > 0
        np.testing.assert_array_equal(n_chain, a_chain)
        assert n_cost == pytest.approx(a_cost, abs=1e-9)


def test_paths_are_collision_free_and_never_shorter_than_exact(small, planner):
    pmap, starts, goals, optimum = small
    checker = ShapelyCollisionCheck(pmap, 0.25)
    astar = AStarPlanner(pmap, robot_radius_m=0.25, resolution_m=0.25)
    fewer = 0
    for start, goal, best in zip(starts, goals, optimum):
        path = planner.plan(start, goal)
        assert path is not None
        assert checker.path_collision_free(path.points)
        assert path.length_m >= best - 1e-6
        np.testing.assert_allclose(path.points[[0, -1]], [start, goal])
        astar.plan(start, goal)
        fewer += planner.last_expansions < astar.last_expansions
        assert planner.last_encoder_ms > 0.0
    assert fewer >= len(starts) // 2  # the learned costs steer the search: fewer expansions than A* mostly


def test_incremental_costs_equal_the_whole_grid_encoded_per_query(small, planner):
    pmap, starts, goals, _ = small
    s = planner.grid.attach(starts[0], planner.model)
    g = planner.grid.attach(goals[0], planner.model)
    map_costs = planner.searcher.cost.copy()
    assert planner._encode_query(s, g, np.inf)
    per_query = planner.searcher.cost.copy()
    planner._restore_map_costs(s, g)
    np.testing.assert_array_equal(planner.searcher.cost, map_costs)
    np.testing.assert_allclose(per_query, planner.cost_map(s, g).reshape(-1), atol=2e-6)
    assert not np.allclose(per_query, map_costs)  # the start and goal do change the costs near them


def test_a_tiny_time_limit_is_the_scored_failure(small):
    pmap, starts, goals, optimum = small
    full = NeuralAStarPlanner(pmap, robot_radius_m=0.25, resolution_m=0.25, encoder="full", time_limit_ms=0.01)
    assert full.plan(starts[0], goals[0]) is None
    assert full.last_expansions is None  # stopped inside the encoder, before any search
    table = pd.DataFrame({"case": [0], "time_ms": [0.5], "length_m": [np.nan], "status": ["timeout"],
                          "collision_free": [np.nan], "expansions": [np.nan], "optimum_m": optimum[:1]})
    summary = summarise_paths({"small": {"neural-astar": table}}, penalty_m=3499.99)
    assert summary.loc[0, "failures"] == 1 and summary.loc[0, "length_m_mean"] == pytest.approx(3499.99)


def test_summary_compares_expansions_and_lengths_with_astar():
    astar = pd.DataFrame({"case": [0, 1, 2], "time_ms": [1.0] * 3, "length_m": [10.0, 20.0, 30.0],
                          "status": ["ok"] * 3, "collision_free": [1] * 3, "expansions": [100, 200, 50],
                          "optimum_m": [10.0, 20.0, 30.0]})
    neural = astar.assign(length_m=[10.0, 21.0, 30.0], expansions=[25, 100, 80])
    ovs = astar.assign(expansions=[np.nan] * 3)
    summary = summarise_paths({"small": {"astar": astar, "neural-astar": neural, "ovs": ovs}}, 3499.99)
    row = summary.set_index("planner").loc["neural-astar"]
    assert row["exp_reduction_pct"] == pytest.approx(100 * (0.75 + 0.5 + 0.0) / 3)
    assert row["no_longer_pct"] == pytest.approx(100 * 2 / 3)
    assert row["expansions_mean"] == pytest.approx(205 / 3)
    assert np.isnan(summary.set_index("planner").loc["ovs", "expansions_mean"])
    assert np.isnan(summary.set_index("planner").loc["astar", "exp_reduction_pct"])


def test_bad_weights_and_settings_are_input_errors(small, tmp_path):
    pmap = small[0]
    with pytest.raises(InputError, match="nowhere.npz"):
        NeuralAStarPlanner(pmap, 0.25, 0.25, weights=str(tmp_path / "nowhere.npz"))
    with pytest.raises(InputError, match="encoder 'gpu'"):
        NeuralAStarPlanner(pmap, 0.25, 0.25, encoder="gpu")
    bad = tmp_path / "bad.npz"
    np.savez(bad, format=np.array("mrtpp-neural-astar/1"))
    with pytest.raises(InputError, match=r"bad\.npz: array 'conv0_weight' is missing"):
        load_weights(bad)


def test_train_writes_weights_the_planner_runs(small, tmp_path):
    # torch comes with the `neural` extra that `make test` installs: no skip
    from mrtpp.baselines.paths.neural_astar.train import TrainingConfig, train_encoder

    config = TrainingConfig(maps=("small",), samples=4, validation=3, epochs=2, batch=2, crop=16, seed=3)
    result = train_encoder(config, tmp_path / "ours.npz")
    assert [m["loss"] > 0 for m in result["history"]] == [True, True]
    assert 0.0 <= result["best"]["exp"] <= 1.0 and 0.0 <= result["best"]["opt"] <= 1.0
    pmap, starts, goals, optimum = small
    ours = NeuralAStarPlanner(pmap, 0.25, 0.25, weights=str(tmp_path / "ours.npz"))
    path = ours.plan(starts[0], goals[0])
    assert path is not None and path.length_m >= optimum[0] - 1e-6


def test_evaluate_scores_the_authors_weights_without_torch():
    from mrtpp.baselines.paths.neural_astar.train import TrainingConfig, evaluate_weights

    config = TrainingConfig(maps=("small",), samples=2, validation=4, crop=16, seed=5)
    metrics = evaluate_weights("authors", config, 4)
    assert 0.0 <= metrics["exp"] <= 1.0 and 0.0 <= metrics["opt"] <= 1.0
    assert metrics["hmean"] <= max(metrics["exp"], metrics["opt"]) + 1e-9


def test_cli_convert_writes_a_loadable_archive(shared_dir, tmp_path):
    from typer.testing import CliRunner

    from mrtpp.cli import app

    result = CliRunner().invoke(app, ["neural-astar", "convert", str(shared_dir / CHECKPOINT),
                                      "--out", str(tmp_path / "w.npz")])
    assert result.exit_code == 0, result.output
    assert "converted from mazes_032_moore_c8.ckpt" in str(load_weights(tmp_path / "w.npz")["source"])
