"""Compiled construction of the matcher's likelihood field (numba, cached to disk).

``stamp_points`` rasterizes the reference points as ``local_maps.rasterize_points`` does
(the same float operations, so the same cells and origin) and writes, around each point's
cell, a stencil of (row offset, col offset, value) for every offset whose quantized
likelihood is not zero, keeping the max per cell: the value of the nearest point, as a
distance transform would give (``match_grids.likelihood_field``; its table does not
increase with distance). Points are stamped straight from their cells, without an
occupancy grid to scan, so the cost follows the points, not the field's area (a front-end
submap's field is about 500 x 450 cells around 1,400 points).
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(nogil=True, cache=True)
def stamp_points(
    points: np.ndarray, resolution_m: float, margin_m: float, stencil: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(uint8 grid (rows = y, cols = x), origin_xy (2,)) of points (n, 2), n > 0: the grid
    spans their bounding box grown by ``margin_m``; per cell, the max stencil value
    (k, 3) int64 (d_row, d_col, value) over the points' cells."""
    low_x, low_y, high_x, high_y = points[0, 0], points[0, 1], points[0, 0], points[0, 1]
    for p in range(points.shape[0]):
        low_x, high_x = min(low_x, points[p, 0]), max(high_x, points[p, 0])
        low_y, high_y = min(low_y, points[p, 1]), max(high_y, points[p, 1])
    origin_x, origin_y = low_x - margin_m, low_y - margin_m
    n_cols = np.int64(math.floor((high_x + margin_m - origin_x) / resolution_m)) + 1
    n_rows = np.int64(math.floor((high_y + margin_m - origin_y) / resolution_m)) + 1
    reach, n_stencil = 0, stencil.shape[0]
    shifts, values = np.empty(n_stencil, dtype=np.int64), np.empty(n_stencil, dtype=np.uint8)
    for k in range(n_stencil):
        reach = max(reach, abs(stencil[k, 0]), abs(stencil[k, 1]))
        shifts[k], values[k] = stencil[k, 0] * n_cols + stencil[k, 1], stencil[k, 2]
    field = np.zeros((n_rows, n_cols), dtype=np.uint8)
    flat = field.reshape(n_rows * n_cols)
    for p in range(points.shape[0]):
        c0 = np.int64(math.floor((points[p, 0] - origin_x) / resolution_m))
        r0 = np.int64(math.floor((points[p, 1] - origin_y) / resolution_m))
        if reach <= r0 < n_rows - reach and reach <= c0 < n_cols - reach:
            base = r0 * n_cols + c0  # the whole stencil on the grid: flat offsets
            for k in range(n_stencil):
                cell = np.uint64(base + shifts[k])  # unsigned (never negative): no wraparound
                if flat[cell] < values[k]:
                    flat[cell] = values[k]
            continue
        for k in range(n_stencil):
            r, c, value = r0 + stencil[k, 0], c0 + stencil[k, 1], stencil[k, 2]
            if 0 <= r < n_rows and 0 <= c < n_cols:
                field[r, c] = max(field[r, c], value)
    return field, np.array([origin_x, origin_y])
