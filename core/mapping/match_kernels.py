"""Compiled inner loops of the scan matcher (numba, cached to disk, GIL released).

* ``bnb_search``: Hess et al.'s depth-first branch and bound over the max-pooled pyramid
  (``match_grids.PooledPyramid``), best child first, pruning every node that cannot beat
  the incumbent under the tie rule (higher sum, else lower (angle, row, col) key). Its
  result is the exhaustive search's optimum, ties included.
* ``window_sums``: bounds-checked field sums of points at integer offsets, every angle:
  the exhaustive search and the covariance surface.
* ``stamp_field``: the quantized likelihood field by stamping, per occupied cell, a table
  of values by squared cell distance and keeping the max (the nearest point wins, as a
  distance transform would say).

The numpy versions in ``match_grids`` and ``branch_and_bound`` stay as the reference
(``MatcherSettings.kernels = "numpy"``); tests check both agree bit for bit. numba caches
the machine code next to this file, or in the user's cache dir when the package is
read-only (``NUMBA_CACHE_DIR`` overrides both).
"""

from __future__ import annotations

import heapq

import numba
import numpy as np

_MIN_SUM = np.iinfo(np.int64).min


@numba.njit(nogil=True, cache=True)
def _score(level: np.ndarray, rows: np.ndarray, cols: np.ndarray, a: int, dr: int, dc: int) -> int:
    """Sum over points of level[rows[a] + dr, cols[a] + dc], 0 off the grid."""
    n_rows, n_cols = level.shape
    total = 0
    for p in range(rows.shape[1]):
        r, c = rows[a, p] + dr, cols[a, p] + dc
        if 0 <= r < n_rows and 0 <= c < n_cols:
            total += level[r, c]
    return total


@numba.njit(nogil=True, cache=True)
def bnb_search(
    levels: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    penalty: np.ndarray,
    half_r: int,
    half_c: int,
    top: int,
) -> tuple[int, int, int, int, int]:
    """(angle, row, col, best_sum, evaluated) over the window of +-half cells at every
    angle: ``levels (top + 1, rows, cols)`` from ``pool_levels`` (the field placed 2^top
    cells in), ``rows, cols (angles, n)`` the points' field cells at offset zero,
    ``penalty (angles,)`` taken off every sum at that angle.

    Best first: nodes are popped by (bound, lowest key); the first leaf popped is the
    optimum under the tie rule (every pose a node covers has no higher sum and no lower
    key), and only nodes that could beat it are ever expanded.
    """
    n_angles, size = rows.shape[0], 1 << top
    shape_r, shape_c = 2 * half_r + 1, 2 * half_c + 1
    shift_r, shift_c = size - half_r, size - half_c  # window index -> level cell offset
    span = n_angles * shape_r * shape_c  # keys are below this
    heap = [(0, 0, 0, 0, 0)]  # (rank, level, angle, row, col): typed by this first entry
    heap.pop()
    for a in range(n_angles):
        for r in range(0, shape_r, size):
            for c in range(0, shape_c, size):
                bound = _score(levels[top], rows, cols, a, r + shift_r, c + shift_c) - penalty[a]
                heap.append((_rank(bound, a, r, c, shape_r, shape_c, span), top, a, r, c))
    evaluated = len(heap)
    heapq.heapify(heap)
    while True:
        rank, level, a, r, c = heapq.heappop(heap)
        if level == 0:
            best_sum = (-rank) // span
            return a, r, c, best_sum, evaluated
        half = 1 << (level - 1)
        for dr in (0, half):
            for dc in (0, half):
                rr, cc = r + dr, c + dc
                if rr < shape_r and cc < shape_c:
                    kid = _score(levels[level - 1], rows, cols, a, rr + shift_r, cc + shift_c)
                    kid -= penalty[a]
                    rank_kid = _rank(kid, a, rr, cc, shape_r, shape_c, span)
                    heapq.heappush(heap, (rank_kid, level - 1, a, rr, cc))
                    evaluated += 1


@numba.njit(nogil=True, cache=True)
def _rank(bound: int, a: int, r: int, c: int, shape_r: int, shape_c: int, span: int) -> int:
    """Heap order (smallest first): higher bound first, then the lower key."""
    return -(bound * span + (span - 1 - (a * shape_r + r) * shape_c - c))


@numba.njit(nogil=True, cache=True)
def window_sums(
    values: np.ndarray, rows: np.ndarray, cols: np.ndarray, offsets_rc: np.ndarray
) -> np.ndarray:
    """(angles, k) int64: per angle a and offset k, the sum of ``values`` (uint8 grid) at
    cells (rows[a] + dr_k, cols[a] + dc_k) of the points, 0 off the grid."""
    n_rows, n_cols = values.shape
    sums = np.zeros((rows.shape[0], offsets_rc.shape[0]), dtype=np.int64)
    for a in range(rows.shape[0]):
        for k in range(offsets_rc.shape[0]):
            dr, dc, total = offsets_rc[k, 0], offsets_rc[k, 1], 0
            for p in range(rows.shape[1]):
                r, c = rows[a, p] + dr, cols[a, p] + dc
                if 0 <= r < n_rows and 0 <= c < n_cols:
                    total += values[r, c]
            sums[a, k] = total
    return sums


@numba.njit(nogil=True, cache=True)
def stamp_field(occupied: np.ndarray, table: np.ndarray, reach: int) -> np.ndarray:
    """uint8 grid like ``occupied``: per cell the max of table[dr^2 + dc^2] over occupied
    cells within ``reach`` cells (table (m,) uint8, non-increasing, taken as 0 from m on;
    reach^2 >= m - 1)."""
    n_rows, n_cols = occupied.shape
    field = np.zeros((n_rows, n_cols), dtype=np.uint8)
    for r in range(n_rows):
        for c in range(n_cols):
            if occupied[r, c] == 0:
                continue
            for dr in range(-reach, reach + 1):
                rr = r + dr
                if rr < 0 or rr >= n_rows:
                    continue
                for dc in range(-reach, reach + 1):
                    cc, d2 = c + dc, dr * dr + dc * dc
                    if 0 <= cc < n_cols and d2 < table.shape[0] and table[d2] > field[rr, cc]:
                        field[rr, cc] = table[d2]
    return field


@numba.njit(nogil=True, cache=True)
def pool_levels(values: np.ndarray, top: int) -> np.ndarray:
    """(top + 1, rows + 2^top, cols + 2^top) uint8: the field ``values`` placed 2^top cells
    from the top-left (zeros before it), level h the max over the 2^h x 2^h window anchored
    at each cell, clipped at the far edges (the same as zeros there)."""
    size = 1 << top
    n_rows, n_cols = values.shape[0] + size, values.shape[1] + size
    levels = np.zeros((top + 1, n_rows, n_cols), dtype=np.uint8)
    levels[0, size:, size:] = values
    across = np.empty((n_rows, n_cols), dtype=np.uint8)
    for h in range(1, top + 1):
        step = 1 << (h - 1)
        previous, current = levels[h - 1], levels[h]
        for r in range(n_rows):
            for c in range(n_cols - step):
                across[r, c] = max(previous[r, c], previous[r, c + step])
            for c in range(max(0, n_cols - step), n_cols):
                across[r, c] = previous[r, c]
        for r in range(n_rows - step):
            for c in range(n_cols):
                current[r, c] = max(across[r, c], across[r + step, c])
        for r in range(max(0, n_rows - step), n_rows):
            for c in range(n_cols):
                current[r, c] = across[r, c]
    return levels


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
    ``match_grids.point_cells`` in its order, so the cells are the same."""
    rows = np.empty((cos_t.shape[0], points.shape[0]), dtype=np.int64)
    cols = np.empty((cos_t.shape[0], points.shape[0]), dtype=np.int64)
    for a in range(cos_t.shape[0]):
        c, s = cos_t[a], sin_t[a]
        for p in range(points.shape[0]):
            qx, qy = points[p, 0], points[p, 1]
            x = c * qx - s * qy + shift_x
            y = s * qx + c * qy + shift_y
            rows[a, p] = np.int64(np.floor(y / resolution_m))
            cols[a, p] = np.int64(np.floor(x / resolution_m))
    return rows, cols
