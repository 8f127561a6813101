"""Shortcut smoothing shared by every path planner (docs/reference-mode.md, 'OVS: smoothing').

From the first node, jump to the farthest later node that is visible (the closed segment touches no
collision polygon), and repeat from there. The paper applies "the same smoothing process" to every
planner's raw path (Section V-A); the next node is always reachable, so the result is never longer.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from mrtpp.maps.geometry import segment_hits_any_edge


@njit(cache=True)
def shortcut_kernel(
    points: np.ndarray,
    count: int,
    edge_start: np.ndarray,
    edge_end: np.ndarray,
    obstacle_bbox: np.ndarray,
    obstacle_edge_offsets: np.ndarray,
    out: np.ndarray,
) -> int:
    """Shortcut the first ``count`` rows of ``points`` into ``out``; return the number of rows written.

    ``out`` needs at least ``count`` rows. The node after the current one is taken without a test
    (it is adjacent on the raw path); farther nodes are tried from the last one backwards.
    """
    if count == 0:
        return 0
    out[0, 0] = points[0, 0]
    out[0, 1] = points[0, 1]
    written = 1
    i = 0
    while i < count - 1:
        j = count - 1
        while j > i + 1:
            if not segment_hits_any_edge(
                points[i, 0], points[i, 1], points[j, 0], points[j, 1],
                edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets,
            ):
                break
            j -= 1
        out[written, 0] = points[j, 0]
        out[written, 1] = points[j, 1]
        written += 1
        i = j
    return written


def shortcut(points: np.ndarray, model) -> np.ndarray:
    """Shortcut-smooth a polyline against a :class:`~mrtpp.planning.collision.CollisionModel`.

    Parameters
    ----------
    points : (k, 2) waypoints in metres, start first, goal last.
    model : the collision model whose collision polygons decide visibility.

    Returns
    -------
    (m, 2) float64 array, m <= k, a subsequence of ``points`` keeping the first and last rows.
    """
    pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
    out = np.empty_like(pts)
    written = shortcut_kernel(
        pts, len(pts), model.edge_start, model.edge_end, model.obstacle_bbox,
        model.obstacle_edge_offsets, out,
    )
    return out[:written].copy()
