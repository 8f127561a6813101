"""Train the ``neural-astar`` planner's encoder on crops of our own maps (beyond the paper; needs PyTorch,
extra ``neural``).

It lives beside the planner because it needs the planner's grids and searches (the encoder itself,
:mod:`mrtpp.baselines.paths.neural_astar`, never imports a baseline).

The authors' training rule (Yonetani et al. 2021, Section 3): the encoder's costs drive a
*differentiable* A* whose every step selects the open cell of least ``f = g_ratio * g + (1 - g_ratio) *
(h + cost)`` by a softmax over ``exp(-f / sqrt(W))`` made one-hot in the forward pass and kept soft in
the backward pass (straight-through); ``g`` (the costs accumulated along the search tree) is treated
as a constant, so the gradient reaches the costs through the current cell's own cost term. The loss is
the mean absolute difference between the search history (the cells selected so far) and the optimal
path map; during training the search stops after ``t_max`` (0.25) of the crop's cells, so a model is
rewarded for finding the goal within a small part of the map.

Data: ``samples + validation`` crops of ``crop x crop`` cells of the Fig. 3 grids of the given maps
(each map at its Fig. 3 robot radius and resolution, :func:`mrtpp.baselines.paths.grid.default_resolution_m`),
each with a random start and goal that our A* connects; the optimal path map is that A* path (octile
costs, no corner cutting). Unlike our search, the differentiable A* lets a diagonal step pass between
two blocked cells, as the authors' does.

Validation, each epoch: our priority-queue search (:class:`mrtpp.baselines.paths.neural_astar.planner.NeuralAStarSearch`,
the authors' inference rule) with the predicted costs against our ``astar`` on the validation crops:
``exp`` the mean reduction of expansions (``max(0, 1 - e / e_astar)``), ``opt`` the share of cell paths
no longer than A*'s (octile length). The weights of the epoch with the best harmonic mean of the two
are written (:mod:`mrtpp.baselines.paths.neural_astar.weights` format).
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from mrtpp.baselines.paths.astar import AStarSearch
from mrtpp.baselines.paths.grid import OccupancyGridModel, default_resolution_m
from mrtpp.baselines.paths.grid_search import octile_cells
from mrtpp.baselines.paths.neural_astar.planner import G_RATIO, TIE_BREAK, NeuralAStarSearch, resolve_weights
from mrtpp.core.errors import InputError
from mrtpp.maps import ROBOT_RADIUS_M, load_map
from mrtpp.baselines.paths.neural_astar.encoder import CNNEncoder
from mrtpp.baselines.paths.neural_astar.weights import CHANNELS, load_weights, save_weights, state_to_arrays
from mrtpp.planning.collision import CollisionModel

T_MAX = 0.25
_MIN_PATH_CELLS = 4
_MAX_TRIES = 200


@dataclass(frozen=True)
class TrainingConfig:
    """Everything a training run depends on (the defaults are the authors' published settings)."""

    maps: tuple[str, ...] = ("small", "medium", "large")
    samples: int = 800
    validation: int = 100
    epochs: int = 50
    batch: int = 100
    learning_rate: float = 0.001
    crop: int = 32
    seed: int = 1234
    init: str | None = None
    t_max: float = T_MAX
    g_ratio: float = G_RATIO


def make_crops(config: TrainingConfig, count: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """``count`` crops with start, goal and the A* optimal path (module docstring), as float32 maps.

    Returns
    -------
    ``{"free", "start", "goal", "path"}``: (count, crop, crop) arrays; ``astar_expansions`` and
    ``astar_length`` (count,): our A*'s expansions and octile cell length on each crop.
    """
    grids = []
    for spec in config.maps:
        pmap = load_map(spec)
        radius = ROBOT_RADIUS_M.get(spec, 2.5)
        model = CollisionModel.from_map(pmap, radius)
        grid = OccupancyGridModel(pmap, model, default_resolution_m(pmap.bounds, radius))
        if grid.nx < config.crop or grid.ny < config.crop:
            raise InputError(f"map '{spec}': its {grid.nx} x {grid.ny} grid is smaller than a {config.crop} crop")
        grids.append(grid.free.reshape(grid.ny, grid.nx))
    side = config.crop
    out = {key: np.zeros((count, side, side), dtype=np.float32) for key in ("free", "start", "goal", "path")}
    out["astar_expansions"] = np.zeros(count)
    out["astar_length"] = np.zeros(count)
    for index in range(count):
        for _ in range(_MAX_TRIES):
            free2d = grids[rng.integers(len(grids))]
            r0 = rng.integers(free2d.shape[0] - side + 1)
            c0 = rng.integers(free2d.shape[1] - side + 1)
            crop = np.ascontiguousarray(free2d[r0:r0 + side, c0:c0 + side])
            cells = np.flatnonzero(crop.reshape(-1))
            if len(cells) < 2 * _MIN_PATH_CELLS:
                continue
            s, g = rng.choice(cells, size=2, replace=False)
            if octile_cells(int(s), int(g), side) < _MIN_PATH_CELLS:
                continue
            search = AStarSearch(crop.reshape(-1), side, side)
            result = search.search(int(s), int(g))
            if result is None or isinstance(result, str):
                continue
            chain, length = result
            out["free"][index] = crop
            out["start"][index].flat[s] = 1.0
            out["goal"][index].flat[g] = 1.0
            out["path"][index].flat[chain] = 1.0
            out["astar_expansions"][index] = search.expansions
            out["astar_length"][index] = length
            break
        else:
            raise InputError(f"maps {', '.join(config.maps)}: no connected {side} x {side} crop found")
    return out


def build_model(init: str | None, seed: int):
    """The authors' CNN encoder as a PyTorch ``nn.Sequential``, random or loaded from a weights archive."""
    import torch
    from torch import nn

    torch.manual_seed(seed)
    blocks = []
    for k in range(len(CHANNELS) - 1):
        blocks += [nn.Conv2d(CHANNELS[k], CHANNELS[k + 1], 3, 1, 1), nn.BatchNorm2d(CHANNELS[k + 1]), nn.ReLU()]
    model = nn.Sequential(*blocks[:-1])
    if init is not None:
        data = load_weights(resolve_weights(init))
        with torch.no_grad():
            for k in range(len(CHANNELS) - 1):
                conv, norm = model[3 * k], model[3 * k + 1]
                conv.weight.copy_(torch.from_numpy(data[f"conv{k}_weight"]))
                conv.bias.copy_(torch.from_numpy(data[f"conv{k}_bias"]))
                norm.weight.copy_(torch.from_numpy(data[f"bn{k}_weight"]))
                norm.bias.copy_(torch.from_numpy(data[f"bn{k}_bias"]))
                norm.running_mean.copy_(torch.from_numpy(data[f"bn{k}_mean"]))
                norm.running_var.copy_(torch.from_numpy(data[f"bn{k}_var"]))
    return model


def differentiable_astar(cost, start, goal, free, g_ratio: float, t_max: float):
    """Search histories (B, H, W) of the differentiable A* (module docstring) on a batch of crops.

    Parameters
    ----------
    cost : (B, H, W) predicted costs (the gradient flows into them).
    start, goal, free : (B, H, W) one-hot start, one-hot goal, free-cell map.
    g_ratio : weight of ``g``; t_max : share of the cells the search may select.
    """
    import torch
    import torch.nn.functional as F

    batch, height, width = cost.shape
    rows = torch.arange(height, dtype=cost.dtype).view(1, height, 1)
    cols = torch.arange(width, dtype=cost.dtype).view(1, 1, width)
    goal_flat = goal.reshape(batch, -1).argmax(-1)
    goal_row = (goal_flat // width).to(cost.dtype).view(batch, 1, 1)
    goal_col = (goal_flat % width).to(cost.dtype).view(batch, 1, 1)
    d_row, d_col = (rows - goal_row).abs(), (cols - goal_col).abs()
    heuristic = torch.maximum(d_row, d_col) + TIE_BREAK * torch.sqrt(d_row ** 2 + d_col ** 2)
    h = heuristic + cost
    neighbours = torch.ones(1, 1, 3, 3, dtype=cost.dtype)
    neighbours[0, 0, 1, 1] = 0.0
    g = torch.zeros_like(cost)
    open_set = start.clone()
    history = torch.zeros_like(cost)
    for _ in range(max(1, int(t_max * height * width))):
        f = g_ratio * g + (1.0 - g_ratio) * h
        weight = torch.exp(-f / math.sqrt(width)) * open_set
        soft = weight / weight.sum((1, 2), keepdim=True).clamp_min(1e-30)
        hard = F.one_hot(soft.reshape(batch, -1).argmax(-1), height * width).to(cost.dtype).view_as(soft)
        selected = hard + soft - soft.detach()
        reached = (hard * goal).sum((1, 2)) > 0.5
        history = torch.clamp(history + selected, 0.0, 1.0)
        unsolved = (~reached).to(cost.dtype).view(batch, 1, 1)
        open_set = torch.clamp(open_set - unsolved * hard, 0.0, 1.0)
        around = F.conv2d(hard.unsqueeze(1), neighbours, padding=1).squeeze(1) * free
        g_via = F.conv2d(((g + cost.detach()) * hard).unsqueeze(1), neighbours, padding=1).squeeze(1)
        update = ((1.0 - open_set) * (1.0 - history.detach()) + open_set * (g > g_via).to(cost.dtype)) * around
        g = g_via * update + g * (1.0 - update)
        open_set = torch.clamp(open_set + update, 0.0, 1.0)
        if bool(reached.all()):
            break
    return history


def validate(model, crops: dict[str, np.ndarray], g_ratio: float) -> dict[str, float]:
    """``exp`` and ``opt`` (module docstring) of a PyTorch model's costs under our priority-queue search."""
    import torch

    model.eval()
    with torch.no_grad():
        inputs = torch.from_numpy(np.stack((crops["free"], crops["start"] + crops["goal"]), axis=1))
        costs = torch.sigmoid(model(inputs))[:, 0].numpy()
    return search_metrics(costs, crops, g_ratio)


def evaluate_weights(weights: str, config: TrainingConfig, count: int) -> dict[str, float]:
    """``exp`` and ``opt`` of a weights archive (``authors``, ``mrtpp`` or a file) on ``count`` fresh crops.

    The crops are those a training run with ``config`` would validate on when ``count`` equals
    ``config.validation`` (same seed, drawn after the training crops). NumPy only: no PyTorch needed.
    """
    rng = np.random.default_rng(config.seed)
    make_crops(config, config.samples, rng)
    crops = make_crops(config, count, rng)
    encoder = CNNEncoder(resolve_weights(weights))
    costs = np.stack([encoder.encode(np.stack((free, start + goal), axis=-1))
                      for free, start, goal in zip(crops["free"], crops["start"], crops["goal"])])
    return search_metrics(costs, crops, config.g_ratio)


def search_metrics(costs: np.ndarray, crops: dict[str, np.ndarray], g_ratio: float) -> dict[str, float]:
    """``exp``, ``opt`` and their harmonic mean ``hmean`` of (N, crop, crop) costs on the crops."""
    side = crops["free"].shape[1]
    reductions, optimal = [], []
    for index in range(len(costs)):
        search = NeuralAStarSearch(crops["free"][index].reshape(-1).astype(np.uint8), side, side, g_ratio=g_ratio)
        search.cost[:] = np.asarray(costs[index], dtype=np.float64).reshape(-1)
        s = int(crops["start"][index].reshape(-1).argmax())
        g = int(crops["goal"][index].reshape(-1).argmax())
        chain, _ = search.search(s, g)
        rows, cols = np.divmod(chain, side)
        diagonal = (np.abs(np.diff(rows)) == 1) & (np.abs(np.diff(cols)) == 1)
        length = float(np.where(diagonal, math.sqrt(2.0), 1.0).sum())
        reductions.append(max(0.0, 1.0 - search.expansions / max(crops["astar_expansions"][index], 1.0)))
        optimal.append(length <= crops["astar_length"][index] + 1e-9)
    exp, opt = float(np.mean(reductions)), float(np.mean(optimal))
    hmean = 2.0 / (1.0 / (opt + 1e-10) + 1.0 / (exp + 1e-10))
    return {"exp": exp, "opt": opt, "hmean": hmean}


def train_encoder(config: TrainingConfig, out: str | os.PathLike,
                  progress: Callable[[int, dict], None] | None = None) -> dict:
    """Train the encoder (module docstring) and write the best epoch's weights to ``out``.

    Returns
    -------
    ``{"best": metrics of the written epoch, "history": per-epoch metrics, "summary": one line}``.

    Raises
    ------
    InputError
        On bad settings, or when PyTorch is not installed (``pip install -e '.[neural]'``).
    """
    try:
        import torch
    except ImportError:
        raise InputError("neural-astar train needs PyTorch: pip install -e '.[neural]'") from None
    if min(config.samples, config.validation, config.epochs, config.batch) < 1 or config.crop < 8:
        raise InputError("neural-astar train: samples, validation, epochs and batch must be positive, crop >= 8")
    rng = np.random.default_rng(config.seed)
    train_set = make_crops(config, config.samples, rng)
    valid_set = make_crops(config, config.validation, rng)
    model = build_model(config.init, config.seed)
    optimiser = torch.optim.RMSprop(model.parameters(), lr=config.learning_rate)
    tensors = {key: torch.from_numpy(train_set[key]) for key in ("free", "start", "goal", "path")}
    best, best_state, history = None, None, []
    generator = torch.Generator().manual_seed(config.seed)
    begin = time.perf_counter()
    for epoch in range(1, config.epochs + 1):
        model.train()
        order = torch.randperm(config.samples, generator=generator)
        losses = []
        for first in range(0, config.samples, config.batch):
            pick = order[first:first + config.batch]
            free, start, goal, path = (tensors[key][pick] for key in ("free", "start", "goal", "path"))
            cost = torch.sigmoid(model(torch.stack((free, start + goal), dim=1)))[:, 0]
            searched = differentiable_astar(cost, start, goal, free, config.g_ratio, config.t_max)
            loss = torch.abs(searched - path).mean()
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            losses.append(loss.item())
        metrics = {"loss": float(np.mean(losses)), **validate(model, valid_set, config.g_ratio),
                   "elapsed_s": time.perf_counter() - begin}
        history.append(metrics)
        if progress is not None:
            progress(epoch, metrics)
        if best is None or metrics["hmean"] > best["hmean"]:
            best = {"epoch": epoch, **metrics}
            best_state = {key: value.detach().clone().numpy() for key, value in model.state_dict().items()}
    arrays = state_to_arrays(best_state, "", "training")
    source = (f"trained by mrtpp neural-astar train on {config.samples} crops of {', '.join(config.maps)} "
              f"({config.crop} cells, seed {config.seed}, epoch {best['epoch']} of {config.epochs})")
    save_weights(out, arrays, source)
    summary = (f"epoch {best['epoch']}: validation exp {100 * best['exp']:.1f}%, opt {100 * best['opt']:.1f}%, "
               f"{best['elapsed_s']:.0f} s")
    return {"best": best, "history": history, "summary": summary}
