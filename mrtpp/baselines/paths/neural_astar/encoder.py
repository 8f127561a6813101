"""The authors' "CNN" cost encoder of Neural A* in NumPy (float32), for a whole grid or any window.

Architecture (Yonetani et al. 2021, encoder "CNN", depth 4): five 3 x 3 convolutions, stride 1,
zero padding 1, channels 2 -> 32 -> 64 -> 128 -> 256 -> 1, each followed by batch norm (evaluation
mode: the stored running statistics, folded here into the convolution's weights and bias) and a ReLU,
except the last; the output is ``cost_scale * sigmoid(.)``, a cost in (0, 1) per grid cell.

Input channels ("m+"): channel 0 is the map, 1 for a free cell and 0 for a blocked one; channel 1 is
the one-hot start map plus the one-hot goal map.

Bigger grids than the 32 x 32 training mazes: the encoder has no pooling, no dense layer and no
global operation, so it is fully convolutional and runs unchanged on a grid of any size; each output
cell sees the 11 x 11 input cells around it (:data:`RECEPTIVE_RADIUS` = 5 cells each way, one per
layer), and zero padding is applied at the grid's edges at every layer, as in PyTorch.
:func:`encode_region` computes the output of any rectangle exactly from the input rectangle grown by
that radius (zero-padded where it meets the grid's edge, cut elsewhere), so a big grid is encoded in
row bands (bounded memory, a clock read between bands) and a query's start and goal windows can be
recomputed alone (:class:`CNNEncoder` docstring).

Each layer is nine matrix products per band (one per 3 x 3 tap, on shifted views of the padded band,
see :func:`_conv3x3`), left to NumPy's BLAS: about 390,000 multiply-adds per output cell.
"""

from __future__ import annotations

import math
import os
import time

import numpy as np

from mrtpp.baselines.paths.neural_astar.weights import CHANNELS, load_weights

RECEPTIVE_RADIUS = len(CHANNELS) - 1
"""Cells each way an output cell depends on: one per 3 x 3 layer (5)."""

BAND_CELLS = 16_384
"""About how many output cells :meth:`CNNEncoder.encode` computes per band (between clock reads)."""


def _conv3x3(padded: np.ndarray, matrices: np.ndarray, bias: np.ndarray, relu: bool) -> np.ndarray:
    """Valid 3 x 3 convolution of ``padded`` (h + 3, w + 2, in), whose last row is spare padding.

    On the row-major flattening of ``padded``, tap ``(dy, dx)`` of every output cell is the same
    contiguous slice shifted by ``dy * (w + 2) + dx`` rows, so each tap is one matrix product on a view
    (no copy); the product runs over ``h x (w + 2)`` cells and the two wrapped columns are dropped.
    """
    rows, cols, channels = padded.shape
    out_h, out_w = rows - 3, cols - 2
    flat = np.ascontiguousarray(padded).reshape(-1, channels)
    span = out_h * cols
    acc = np.empty((span, matrices.shape[2]), dtype=np.float32)
    np.matmul(flat[:span], matrices[0], out=acc)
    tap = np.empty_like(acc)
    for k in range(1, 9):
        offset = (k // 3) * cols + k % 3
        np.matmul(flat[offset:offset + span], matrices[k], out=tap)
        acc += tap
    acc += bias
    if relu:
        np.maximum(acc, 0.0, out=acc)
    return acc.reshape(out_h, cols, -1)[:, :out_w]


class EncoderTimeout(Exception):
    """The deadline passed while the whole grid was being encoded."""


class CNNEncoder:
    """The Neural A* cost encoder with weights from an archive (:mod:`mrtpp.baselines.paths.neural_astar.weights`).

    Parameters
    ----------
    weights_path : a ``.npz`` archive of :data:`mrtpp.baselines.paths.neural_astar.weights.WEIGHTS_FORMAT`.

    Notes
    -----
    The costs depend on the query only through input channel 1, which is zero except at the start
    and the goal. So the costs of a query equal the costs of the map alone (channel 1 all zero)
    except within :data:`RECEPTIVE_RADIUS` cells of the start or the goal; :meth:`encode_region`
    gives those two windows exactly.
    """

    def __init__(self, weights_path: str | os.PathLike) -> None:
        data = load_weights(weights_path)
        eps = float(data["bn_eps"])
        self.cost_scale = float(data["cost_scale"])
        self.layers: list[tuple[np.ndarray, np.ndarray]] = []  # (9, in, out) taps, (out,) bias
        for k in range(len(CHANNELS) - 1):
            scale = data[f"bn{k}_weight"] / np.sqrt(data[f"bn{k}_var"] + eps)
            weight = data[f"conv{k}_weight"] * scale[:, None, None, None]
            bias = (data[f"conv{k}_bias"] - data[f"bn{k}_mean"]) * scale + data[f"bn{k}_bias"]
            # (out, in, dy, dx) -> nine (in, out) matrices, tap dy * 3 + dx
            matrices = np.ascontiguousarray(weight.transpose(2, 3, 1, 0).reshape(9, weight.shape[1], -1))
            self.layers.append((matrices.astype(np.float32), bias.astype(np.float32)))
        self.source = str(data["source"])

    @staticmethod
    def inputs(free: np.ndarray, start: tuple[int, int] | None, goal: tuple[int, int] | None) -> np.ndarray:
        """The (rows, cols, 2) float32 input: free-cell map and one-hot start plus one-hot goal."""
        x = np.zeros(free.shape + (2,), dtype=np.float32)
        x[..., 0] = free != 0
        for cell in (start, goal):
            if cell is not None:
                x[cell[0], cell[1], 1] += 1.0
        return x

    def encode_region(self, x: np.ndarray, rows: tuple[int, int], cols: tuple[int, int]) -> np.ndarray:
        """Exact encoder output on ``x[rows[0]:rows[1], cols[0]:cols[1]]`` (module docstring).

        Parameters
        ----------
        x : (H, W, 2) input of the whole grid (:meth:`inputs`).
        rows, cols : half-open ranges of output cells.

        Returns
        -------
        (rows, cols) float32 costs.
        """
        height, width = x.shape[:2]
        r0, r1 = rows
        c0, c1 = cols
        a0, a1 = max(r0 - RECEPTIVE_RADIUS, 0), min(r1 + RECEPTIVE_RADIUS, height)
        b0, b1 = max(c0 - RECEPTIVE_RADIUS, 0), min(c1 + RECEPTIVE_RADIUS, width)
        h = x[a0:a1, b0:b1]
        last = len(self.layers) - 1
        for index, (matrices, bias) in enumerate(self.layers):
            # zero padding at the grid's edges; elsewhere the window shrinks by one cell per layer
            pads = (int(a0 == 0), int(a1 == height), int(b0 == 0), int(b1 == width))
            h = _conv3x3(np.pad(h, ((pads[0], pads[1] + 1), (pads[2], pads[3]), (0, 0))), matrices, bias,
                         relu=index < last)
            a0, a1 = a0 + 1 - pads[0], a1 - 1 + pads[1]
            b0, b1 = b0 + 1 - pads[2], b1 - 1 + pads[3]
        logits = h[r0 - a0:r1 - a0, c0 - b0:c1 - b0, 0]
        return (self.cost_scale / (1.0 + np.exp(-logits))).astype(np.float32)

    def encode(self, x: np.ndarray, deadline_s: float = math.inf) -> np.ndarray:
        """Encoder output of the whole grid, in row bands of about :data:`BAND_CELLS` cells.

        Parameters
        ----------
        x : (H, W, 2) input (:meth:`inputs`).
        deadline_s : ``time.perf_counter()`` value after which it stops (checked between bands).

        Raises
        ------
        EncoderTimeout
            When the deadline passed before the last band.
        """
        height, width = x.shape[:2]
        band = max(1, BAND_CELLS // width)
        costs = np.empty((height, width), dtype=np.float32)
        for r0 in range(0, height, band):
            if time.perf_counter() > deadline_s:
                raise EncoderTimeout
            r1 = min(r0 + band, height)
            costs[r0:r1] = self.encode_region(x, (r0, r1), (0, width))
        return costs
