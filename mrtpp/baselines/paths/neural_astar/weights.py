"""The project's weights format for the Neural A* encoder: one ``.npz`` archive, no framework needed.

Keys (``k`` = 0..4, the five convolution + batch-norm blocks of the authors' "CNN" encoder):
``conv{k}_weight`` (out, in, 3, 3), ``conv{k}_bias`` (out,), ``bn{k}_weight``, ``bn{k}_bias``,
``bn{k}_mean``, ``bn{k}_var`` (out,), all float32; ``bn_eps`` (batch-norm epsilon), ``cost_scale``
(the constant the sigmoid output is multiplied by, 1.0 for the authors' model), ``format``
(:data:`WEIGHTS_FORMAT`) and ``source`` (one line of provenance).

:func:`convert_checkpoint` writes it from the authors' PyTorch Lightning checkpoint, read by
:func:`mrtpp.baselines.paths.neural_astar.checkpoint.read_checkpoint` (no pickled code runs); training writes it too.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

import numpy as np

from mrtpp.core.errors import InputError
from mrtpp.baselines.paths.neural_astar.checkpoint import read_checkpoint

WEIGHTS_FORMAT = "mrtpp-neural-astar/1"
CHANNELS = (2, 32, 64, 128, 256, 1)
"""Channels of the authors' depth-4 CNN encoder: input "m+" (map, start + goal), then 32 ... 256, 1."""

BN_EPS = 1e-5
"""PyTorch's default batch-norm epsilon, used by the authors' model."""

PRETRAINED = "mazes_032_moore_c8.npz"
"""The authors' published model, converted (``data/``; licence in ``data/LICENSE``)."""

OURS = "mrtpp_crops_032.npz"
"""The same model trained by ``mrtpp neural-astar train`` on crops of our maps (``data/``)."""

_LIGHTNING_LAYERS = (0, 3, 6, 9, 12)
"""Index of block ``k``'s convolution in the authors' ``nn.Sequential``; its batch norm is the next."""


def builtin_weights(name: str) -> Path:
    """Path of a weights archive shipped in ``mrtpp/baselines/paths/neural_astar/data/`` (e.g. :data:`PRETRAINED`)."""
    return Path(str(resources.files("mrtpp.baselines.paths.neural_astar") / "data" / name))


def state_to_arrays(state: dict, prefix: str, source: str) -> dict[str, np.ndarray]:
    """Our archive's arrays from a state dict with keys ``<prefix>N.weight`` etc. (N: Sequential index).

    Raises
    ------
    InputError
        When a key is missing or a shape differs from the authors' architecture (:data:`CHANNELS`).
    """
    arrays = {}
    for k, index in enumerate(_LIGHTNING_LAYERS):
        cin, cout = CHANNELS[k], CHANNELS[k + 1]
        wanted = {
            f"conv{k}_weight": (f"{prefix}{index}.weight", (cout, cin, 3, 3)),
            f"conv{k}_bias": (f"{prefix}{index}.bias", (cout,)),
            f"bn{k}_weight": (f"{prefix}{index + 1}.weight", (cout,)),
            f"bn{k}_bias": (f"{prefix}{index + 1}.bias", (cout,)),
            f"bn{k}_mean": (f"{prefix}{index + 1}.running_mean", (cout,)),
            f"bn{k}_var": (f"{prefix}{index + 1}.running_var", (cout,)),
        }
        for ours, (theirs, shape) in wanted.items():
            if theirs not in state:
                raise InputError(f"{source}: no '{theirs}' in the state dict")
            value = np.asarray(state[theirs], dtype=np.float32)
            if value.shape != shape:
                raise InputError(f"{source}: '{theirs}' has shape {value.shape}, expected {shape}")
            arrays[ours] = value
    return arrays


def save_weights(path: str | os.PathLike, arrays: dict[str, np.ndarray], source: str,
                 cost_scale: float = 1.0) -> Path:
    """Write an archive of :data:`WEIGHTS_FORMAT` with ``arrays`` from :func:`state_to_arrays`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, format=np.array(WEIGHTS_FORMAT), source=np.array(source),
                        bn_eps=np.array(BN_EPS), cost_scale=np.array(float(cost_scale)), **arrays)
    return path


def convert_checkpoint(checkpoint: str | os.PathLike, out: str | os.PathLike) -> Path:
    """Convert the authors' Lightning checkpoint (keys ``planner.encoder.model.N.*``) to our archive.

    The checkpoint is read by :func:`~mrtpp.baselines.paths.neural_astar.checkpoint.read_checkpoint`, which runs no code
    from the file. The encoder's ``const`` is 1.0 unless the checkpoint holds
    ``planner.encoder.const``.
    """
    source = Path(checkpoint).name
    content = read_checkpoint(checkpoint)
    if not isinstance(content, dict) or not isinstance(content.get("state_dict"), dict):
        raise InputError(f"{source}: no 'state_dict' in the checkpoint")
    state = content["state_dict"]
    arrays = state_to_arrays(state, "planner.encoder.model.", source)
    const = float(np.asarray(state.get("planner.encoder.const", 1.0)).reshape(-1)[0])
    epoch = content.get("epoch", "?")
    return save_weights(out, arrays, f"converted from {source} (epoch {epoch})", cost_scale=const)


def load_weights(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read and check an archive of :data:`WEIGHTS_FORMAT`; returns its arrays (float32, shapes checked).

    Raises
    ------
    InputError
        On an unreadable file, another format, or a missing or misshapen array.
    """
    source = Path(path).name
    try:
        with np.load(path, allow_pickle=False) as archive:
            data = {key: archive[key] for key in archive.files}
    except (OSError, ValueError) as err:
        raise InputError(f"{source}: cannot read weights ({err})") from None
    if str(data.get("format", "")) != WEIGHTS_FORMAT:
        raise InputError(f"{source}: format is not '{WEIGHTS_FORMAT}'")
    for k in range(len(CHANNELS) - 1):
        cin, cout = CHANNELS[k], CHANNELS[k + 1]
        shapes = {f"conv{k}_weight": (cout, cin, 3, 3), f"conv{k}_bias": (cout,), f"bn{k}_weight": (cout,),
                  f"bn{k}_bias": (cout,), f"bn{k}_mean": (cout,), f"bn{k}_var": (cout,)}
        for key, shape in shapes.items():
            if key not in data:
                raise InputError(f"{source}: array '{key}' is missing")
            if data[key].shape != shape:
                raise InputError(f"{source}: array '{key}' has shape {data[key].shape}, expected {shape}")
    for key in ("bn_eps", "cost_scale"):
        if key not in data:
            raise InputError(f"{source}: array '{key}' is missing")
    return data
