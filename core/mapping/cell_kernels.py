"""Compiled cell arithmetic of the scan matcher (numba, cached to disk, GIL released).

* ``cells_of_points``: the field cells of the query points at every angle of a search.
* ``sort_angle``: one angle's points sorted by how their reads at a window of offsets fall
  on a grid: those on it at every offset are summed by flat index without checks, those
  off it at every offset (they read only zeros) are dropped, and only the rest are
  checked; integer sums, so the same. ``match_kernels.bnb_search`` sorts an angle only
  when it first expands one of its nodes.
* ``window_sums``: bounds-checked field sums of points at integer offsets, every angle:
  the exhaustive search and the covariance surface.

The numpy versions in ``match_grids`` stay as the reference (``MatcherSettings.kernels =
"numpy"``); tests check both agree bit for bit.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(nogil=True, cache=True)
def sort_angle(
    rows: np.ndarray,
    cols: np.ndarray,
    a: int,
    low: tuple[int, int],
    high: tuple[int, int],
    shape_rc: tuple[int, int],
    sorted_points: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
) -> None:
    """Fill angle ``a`` of ``sorted_points`` (bases (angles, n): flat cells at offset zero
    of the points on the grid ``shape_rc`` at every offset from ``low`` to ``high`` (row,
    col); their counts (angles,); edge_rc (2, angles, n): rows and cols of the points on
    it at some offsets only; their counts) from the cells ``rows, cols (angles, n)``."""
    bases, n_in, edge_rc, n_edge = sorted_points
    k_in, k_edge = 0, 0
    for p in range(rows.shape[1]):
        r, c = rows[a, p], cols[a, p]
        if r + high[0] < 0 or r + low[0] >= shape_rc[0]:
            continue
        if c + high[1] < 0 or c + low[1] >= shape_rc[1]:
            continue
        rows_in = r + low[0] >= 0 and r + high[0] < shape_rc[0]
        if rows_in and c + low[1] >= 0 and c + high[1] < shape_rc[1]:
            bases[a, k_in] = r * shape_rc[1] + c
            k_in += 1
        else:
            edge_rc[0, a, k_edge], edge_rc[1, a, k_edge] = r, c
            k_edge += 1
    n_in[a], n_edge[a] = k_in, k_edge


@numba.njit(nogil=True, cache=True)
def unsorted_points(n_angles: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Room for ``sort_angle`` to sort n points at each angle; counts -1 (not sorted)."""
    return (
        np.empty((n_angles, n), dtype=np.int64),
        np.full(n_angles, -1, dtype=np.int64),
        np.empty((2, n_angles, n), dtype=np.int64),
        np.zeros(n_angles, dtype=np.int64),
    )


@numba.njit(nogil=True, cache=True)
def _sorted_score(
    grid: np.ndarray,
    flat: np.ndarray,
    sorted_points: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    a: int,
    dr: int,
    dc: int,
) -> int:
    """Sum over points of grid[row + dr, col + dc] (0 off it), the points of angle ``a``
    sorted by ``sort_angle``; ``flat`` is the grid raveled."""
    bases, n_in, edge_rc, n_edge = sorted_points
    n_rows, n_cols = grid.shape
    offset, total = dr * n_cols + dc, 0
    for p in range(n_in[a]):  # an unsigned index (never negative): no wraparound arithmetic
        total += flat[np.uint64(bases[a, p] + offset)]
    for p in range(n_edge[a]):
        r, c = edge_rc[0, a, p] + dr, edge_rc[1, a, p] + dc
        if 0 <= r < n_rows and 0 <= c < n_cols:
            total += grid[r, c]
    return total


@numba.njit(nogil=True, cache=True)
def window_sums(
    values: np.ndarray, rows: np.ndarray, cols: np.ndarray, offsets_rc: np.ndarray
) -> np.ndarray:
    """(angles, k) int64: per angle a and offset k, the sum of ``values`` (uint8 grid) at
    cells (rows[a] + dr_k, cols[a] + dc_k) of the points, 0 off the grid."""
    n_rows, n_cols = values.shape
    sums = np.zeros((rows.shape[0], offsets_rc.shape[0]), dtype=np.int64)
    if offsets_rc.shape[0] == 0:
        return sums
    low = (offsets_rc[:, 0].min(), offsets_rc[:, 1].min())
    high = (offsets_rc[:, 0].max(), offsets_rc[:, 1].max())
    points = unsorted_points(rows.shape[0], rows.shape[1])
    flat = values.reshape(n_rows * n_cols)
    for a in range(rows.shape[0]):
        sort_angle(rows, cols, a, low, high, (n_rows, n_cols), points)
        for k in range(offsets_rc.shape[0]):
            sums[a, k] = _sorted_score(values, flat, points, a, offsets_rc[k, 0], offsets_rc[k, 1])
    return sums


@numba.njit(nogil=True, cache=True)
def cells_of_points(
    cos_t: np.ndarray,
    sin_t: np.ndarray,
    points: np.ndarray,
    shift_x: float,
    shift_y: float,
    resolution_m: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Field cells (rows, cols), each (angles, n) int64, of points (n, 2) rotated by each
    angle (cos_t, sin_t (angles,)) and shifted; the float operations of
    ``match_grids.point_cells`` in its order, so the cells are the same. The coordinates
    are read apart first and each angle's cells written as a row: the loop then runs in
    vector registers (the divisions bound it), twice as fast."""
    n = points.shape[0]
    qx, qy = np.empty(n), np.empty(n)
    for p in range(n):
        qx[p], qy[p] = points[p, 0], points[p, 1]
    rows = np.empty((cos_t.shape[0], n), dtype=np.int64)
    cols = np.empty((cos_t.shape[0], n), dtype=np.int64)
    for a in range(cos_t.shape[0]):
        c, s, rows_a, cols_a = cos_t[a], sin_t[a], rows[a], cols[a]
        for p in range(n):
            x = c * qx[p] - s * qy[p] + shift_x
            y = s * qx[p] + c * qy[p] + shift_y
            rows_a[p] = np.int64(np.floor(y / resolution_m))
            cols_a[p] = np.int64(np.floor(x / resolution_m))
    return rows, cols
