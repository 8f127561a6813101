"""Make ``reference.npz`` once with the original framework (PyTorch), for tests/baselines/paths/neural_astar/test_neural_astar.py.

Run from the repository root with the ``neural`` extra installed::

    python tests/data/neural_astar/make_reference.py ../shared/models/neural-astar/mazes_032_moore_c8.ckpt

It builds the authors' CNN encoder (depth 4) in PyTorch, loads the checkpoint with
``torch.load(weights_only=True)`` (independently of our own reader), and stores a fixed seeded input
of 37 x 53 cells (a non-square grid larger than the 32 x 32 training mazes) with its output.
"""

import sys
from pathlib import Path

import numpy as np
import torch

from mrtpp.baselines.paths.neural_astar.train import build_model

PREFIX = "planner.encoder.model."


def main(checkpoint: str) -> None:
    state = torch.load(checkpoint, weights_only=True, map_location="cpu")["state_dict"]
    model = build_model(None, 0)
    model.load_state_dict({k[len(PREFIX):]: v for k, v in state.items() if k.startswith(PREFIX)})
    model.eval()
    rng = np.random.default_rng(20210701)
    free = (rng.random((37, 53)) > 0.35).astype(np.float32)
    start, goal = (2, 3), (33, 47)
    free[start] = free[goal] = 1.0
    inputs = np.zeros((1, 2, 37, 53), dtype=np.float32)
    inputs[0, 0] = free
    inputs[0, 1][start] += 1.0
    inputs[0, 1][goal] += 1.0
    with torch.no_grad():
        costs = torch.sigmoid(model(torch.from_numpy(inputs)))[0, 0].numpy()
    out = Path(__file__).with_name("reference.npz")
    np.savez_compressed(out, free=free, start=np.array(start), goal=np.array(goal), costs=costs,
                        torch_version=np.array(torch.__version__))
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1])
