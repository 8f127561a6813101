"""Seeded start/goal queries on a map, shared by the path planners' tests."""

import numpy as np


def free_pairs(model, pmap, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Up to ``n`` starts and ``n`` goals (metres), uniform in the map's task area and free for ``model``."""
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = pmap.task_area
    points = rng.uniform((xmin, ymin), (xmax, ymax), size=(20 * n, 2))
    points = points[model.points_free(points)]
    return points[:n], points[n:2 * n]
