"""TSPLIB's edge weights: the distance functions of its coordinate types and the layouts of explicit matrices.

Definitions from Reinelt, "TSPLIB 95" (Universität Heidelberg, 1995), Section 2, with the GEO conversion
of the TSPLIB FAQ (degrees truncated, not rounded, and ``PI = 3.141592``). ``nint(x)`` is
``floor(x + 0.5)``. Every function maps an ``(n, 2)`` array of coordinates to the ``(n, n)`` matrix of
distances between all pairs (float64; whole numbers unless ``real``), vectorised with NumPy in
``O(n^2)`` time and memory; the diagonal is 0.

- ``EUC_2D``: ``nint(sqrt(dx^2 + dy^2))``; ``real=True`` gives the unrounded Euclidean distance.
- ``CEIL_2D``: ``ceil(sqrt(dx^2 + dy^2))``; ``real=True`` as for ``EUC_2D``.
- ``ATT`` (pseudo-Euclidean): ``r = sqrt((dx^2 + dy^2) / 10)``, then ``t = nint(r)``, plus one where
  ``t < r``.
- ``GEO``: coordinates are latitude (x) and longitude (y) written ``DDD.MM`` (degrees, then minutes as
  the first two decimals). Each becomes ``PI * (deg + 5 * min / 3) / 180`` radians, ``deg`` the
  coordinate truncated towards zero and ``min`` the rest; the distance in kilometres on a sphere of
  radius 6378.388 is ``int(RRR * acos(0.5 * ((1 + q1) q2 - (1 - q1) q3)) + 1)`` with
  ``q1 = cos(lon_i - lon_j)``, ``q2 = cos(lat_i - lat_j)``, ``q3 = cos(lat_i + lat_j)``.
- ``EXPLICIT``: the numbers of ``EDGE_WEIGHT_SECTION`` in one of :data:`EXPLICIT_FORMATS`.
"""

from __future__ import annotations

import numpy as np

GEO_PI = 3.141592
"""The value of pi in TSPLIB's GEO conversion (not ``math.pi``: the published optima use this one)."""
GEO_RADIUS_KM = 6378.388
"""TSPLIB's Earth radius for GEO distances."""

EXPLICIT_FORMATS = ("FULL_MATRIX", "UPPER_ROW", "LOWER_ROW", "UPPER_DIAG_ROW", "LOWER_DIAG_ROW",
                    "UPPER_COL", "LOWER_COL", "UPPER_DIAG_COL", "LOWER_DIAG_COL")
"""The explicit matrix layouts of TSPLIB: all but ``FULL_MATRIX`` give one triangle of a symmetric matrix."""

_ROW_LAYOUT = {"UPPER_COL": "LOWER_ROW", "LOWER_COL": "UPPER_ROW", "UPPER_DIAG_COL": "LOWER_DIAG_ROW",
               "LOWER_DIAG_COL": "UPPER_DIAG_ROW"}
"""A triangle read column by column holds the same numbers as the other triangle read row by row."""


def _nint(values: np.ndarray) -> np.ndarray:
    """TSPLIB's ``nint`` for non-negative values, in place: the nearest integer, halves up."""
    values += 0.5
    return np.floor(values, out=values)


def _squared_gaps(points: np.ndarray) -> np.ndarray:
    """``(n, n)`` squared Euclidean distances ``dx * dx + dy * dy``, with no ``(n, n)`` array beyond the
    two of the coordinate gaps."""
    dx = points[:, 0, None] - points[None, :, 0]
    dy = points[:, 1, None] - points[None, :, 1]
    dx *= dx
    dy *= dy
    dx += dy
    return dx


def _distances(points: np.ndarray) -> np.ndarray:
    """``(n, n)`` Euclidean distances, ``sqrt(dx * dx + dy * dy)`` as TSPLIB writes them."""
    squared = _squared_gaps(points)
    return np.sqrt(squared, out=squared)


def euc_2d(points: np.ndarray, real: bool = False) -> np.ndarray:
    """``EUC_2D``: Euclidean distances, rounded to the nearest integer unless ``real``."""
    distances = _distances(points)
    return distances if real else _nint(distances)


def ceil_2d(points: np.ndarray, real: bool = False) -> np.ndarray:
    """``CEIL_2D``: Euclidean distances, rounded up unless ``real``."""
    distances = _distances(points)
    return distances if real else np.ceil(distances, out=distances)


def att(points: np.ndarray) -> np.ndarray:
    """``ATT``: pseudo-Euclidean distances, ``sqrt(d^2 / 10)`` rounded to the nearest integer, and up."""
    scaled = _squared_gaps(points)
    scaled /= 10.0
    np.sqrt(scaled, out=scaled)  # the root of d^2 / 10, as defined: a whole value stays whole
    rounded = _nint(scaled.copy())
    rounded[rounded < scaled] += 1.0
    return rounded


def _geo_radians(coordinate: np.ndarray) -> np.ndarray:
    degrees = np.trunc(coordinate)
    return GEO_PI * (degrees + 5.0 * (coordinate - degrees) / 3.0) / 180.0


def geo(points: np.ndarray) -> np.ndarray:
    """``GEO``: great-circle distances in whole kilometres from ``DDD.MM`` latitude (x) and longitude (y)."""
    latitude, longitude = _geo_radians(points[:, 0]), _geo_radians(points[:, 1])
    q1 = np.cos(longitude[:, None] - longitude[None, :])
    q2 = np.cos(latitude[:, None] - latitude[None, :])
    q3 = np.cos(latitude[:, None] + latitude[None, :])
    cosine = np.clip(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3), -1.0, 1.0)
    distances = np.trunc(GEO_RADIUS_KM * np.arccos(cosine) + 1.0)
    np.fill_diagonal(distances, 0.0)
    return distances


COORDINATE_TYPES = {"EUC_2D": euc_2d, "CEIL_2D": ceil_2d, "ATT": att, "GEO": geo}
"""The coordinate-based ``EDGE_WEIGHT_TYPE`` values read here, and their distance functions."""
REAL_TYPES = ("EUC_2D", "CEIL_2D")
"""The types whose rounding can be left out (``real=True``): both round a Euclidean distance."""


def explicit_count(layout: str, n: int) -> int:
    """How many numbers an ``EDGE_WEIGHT_SECTION`` of ``layout`` holds for ``n`` nodes."""
    layout = _ROW_LAYOUT.get(layout, layout)
    return {"FULL_MATRIX": n * n, "UPPER_ROW": n * (n - 1) // 2, "LOWER_ROW": n * (n - 1) // 2,
            "UPPER_DIAG_ROW": n * (n + 1) // 2, "LOWER_DIAG_ROW": n * (n + 1) // 2}[layout]


def explicit_matrix(values: np.ndarray, layout: str, n: int) -> np.ndarray:
    """The ``(n, n)`` matrix of an ``EDGE_WEIGHT_SECTION``'s numbers (``explicit_count`` of them), diagonal 0.

    ``FULL_MATRIX`` is read row by row as it stands (it may be asymmetric, as in ``ATSP`` files); a
    triangle fills both halves of a symmetric matrix. Whatever the file puts on the diagonal (often a
    large number in ``ATSP`` files) is replaced by 0: no route goes from a node to itself.
    """
    layout = _ROW_LAYOUT.get(layout, layout)
    if layout == "FULL_MATRIX":
        matrix = np.array(values, dtype=np.float64).reshape(n, n)
    else:
        rows, cols = {"UPPER_ROW": np.triu_indices(n, 1), "LOWER_ROW": np.tril_indices(n, -1),
                      "UPPER_DIAG_ROW": np.triu_indices(n, 0), "LOWER_DIAG_ROW": np.tril_indices(n, 0)}[layout]
        matrix = np.zeros((n, n))
        matrix[rows, cols] = values
        matrix[cols, rows] = values
    np.fill_diagonal(matrix, 0.0)
    return matrix
