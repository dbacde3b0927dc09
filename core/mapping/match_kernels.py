"""Compiled inner loops of the scan matcher (numba, cached to disk, GIL released).

* ``bnb_search``: Hess et al.'s depth-first branch and bound over the max-pooled pyramid
  (``match_grids.PooledPyramid``), best child first, pruning every node that cannot beat
  the incumbent under the tie rule (higher sum, else lower (angle, row, col) key). Its
  result is the exhaustive search's optimum, ties included.
* ``window_sums``: bounds-checked field sums of points at integer offsets, every angle:
  the exhaustive search and the covariance surface.

Both first sort each angle's points (``_partition``): those on the grid at every offset of
the search are summed by flat index without checks, those off it at every offset (they
read only zeros) are dropped, and only the rest are checked; integer sums, so the same.
The likelihood field is stamped in ``field_kernels``.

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


def frozen_view(array: np.ndarray) -> np.ndarray:
    """A read-only view: numba compiles (and loads from its cache) one machine code per
    argument type, writable and read-only arrays being two; kernels take one kind."""
    view = array.view()
    view.flags.writeable = False
    return view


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
def _partition(
    rows: np.ndarray,
    cols: np.ndarray,
    low: tuple[int, int],
    high: tuple[int, int],
    shape_rc: tuple[int, int],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The points of each angle sorted by how their reads fall on the grid ``shape_rc`` at
    offsets ``low`` to ``high`` (row, col): (bases (angles, n) flat cells at offset zero of
    the points on the grid at every offset, first; their counts (angles,); rows and cols
    (angles, n) of the points on it at some offsets, after them; their counts). Points off
    it at every offset read only zeros and are left out: every sum is the same integer."""
    n_angles, n = rows.shape
    bases = np.empty((n_angles, n), dtype=np.int64)
    edge_rc = np.empty((2, n_angles, n), dtype=np.int64)
    n_in, n_edge = np.zeros(n_angles, dtype=np.int64), np.zeros(n_angles, dtype=np.int64)
    spare = np.empty((2, n), dtype=np.int64)
    for a in range(n_angles):
        for p in range(n):
            r, c = rows[a, p], cols[a, p]
            if r + high[0] < 0 or r + low[0] >= shape_rc[0]:
                continue
            if c + high[1] < 0 or c + low[1] >= shape_rc[1]:
                continue
            rows_in = r + low[0] >= 0 and r + high[0] < shape_rc[0]
            if rows_in and c + low[1] >= 0 and c + high[1] < shape_rc[1]:
                bases[a, n_in[a]] = r * shape_rc[1] + c
                n_in[a] += 1
            else:
                spare[0, n_edge[a]], spare[1, n_edge[a]] = r, c
                n_edge[a] += 1
        for e in range(n_edge[a]):
            edge_rc[0, a, n_in[a] + e], edge_rc[1, a, n_in[a] + e] = spare[0, e], spare[1, e]
    return bases, n_in, edge_rc, n_edge


@numba.njit(nogil=True, cache=True)
def _sorted_score(
    grid: np.ndarray,
    flat: np.ndarray,
    sorted_points: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    a: int,
    dr: int,
    dc: int,
) -> int:
    """``_score`` of points sorted by ``_partition``: ``grid`` a level, ``flat`` it raveled."""
    bases, n_in, edge_rc, n_edge = sorted_points
    n_rows, n_cols = grid.shape
    offset, total = dr * n_cols + dc, 0
    for p in range(n_in[a]):
        total += flat[bases[a, p] + offset]
    for p in range(n_in[a], n_in[a] + n_edge[a]):
        r, c = edge_rc[0, a, p] + dr, edge_rc[1, a, p] + dc
        if 0 <= r < n_rows and 0 <= c < n_cols:
            total += grid[r, c]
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
    budget: int,
) -> tuple[int, int, int, int, int]:
    """(angle, row, col, best_sum, evaluated) over the window of +-half cells at every
    angle: ``levels (top + 1, rows, cols)`` from ``match_grids.pooled_levels`` (the field
    placed 2^top cells in), ``rows, cols (angles, n)`` the points' field cells at offset
    zero, ``penalty (angles,)`` taken off every sum at that angle.

    Best first: nodes are popped by (bound, lowest key); the first leaf popped is the
    optimum under the tie rule (every pose a node covers has no higher sum and no lower
    key), and only nodes that could beat it are ever expanded. A search that has scored
    ``budget`` nodes without finishing descends from the best open node, best child
    first, to a leaf and returns it with its sum: a bounded cost, not surely the optimum.
    """
    n_angles, size = rows.shape[0], 1 << top
    shape_r, shape_c = 2 * half_r + 1, 2 * half_c + 1
    shift_r, shift_c = size - half_r, size - half_c  # window index -> level cell offset
    span = n_angles * shape_r * shape_c  # keys are below this
    grid = (levels.shape[1], levels.shape[2])
    flat = levels.reshape((levels.shape[0], grid[0] * grid[1]))
    far = (shape_r - 1 + shift_r, shape_c - 1 + shift_c)
    points = _partition(rows, cols, (shift_r, shift_c), far, grid)
    heap = [(0, 0, 0, 0, 0)]  # (rank, level, angle, row, col): typed by this first entry
    heap.pop()
    for a in range(n_angles):
        for r in range(0, shape_r, size):
            for c in range(0, shape_c, size):
                bound = _sorted_score(levels[top], flat[top], points, a, r + shift_r, c + shift_c)
                bound -= penalty[a]
                heap.append((_rank(bound, a, r, c, shape_r, shape_c, span), top, a, r, c))
    evaluated = len(heap)
    heapq.heapify(heap)
    while True:
        rank, level, a, r, c = heapq.heappop(heap)
        if level == 0:
            best_sum = (-rank) // span
            return a, r, c, best_sum, evaluated
        if evaluated >= budget:
            return _dive(
                levels, rows, cols, penalty, (level, a, r, c), (shape_r, shape_c), evaluated
            )
        half = 1 << (level - 1)
        for dr in (0, half):
            for dc in (0, half):
                rr, cc = r + dr, c + dc
                if rr < shape_r and cc < shape_c:
                    kid = _sorted_score(
                        levels[level - 1], flat[level - 1], points, a, rr + shift_r, cc + shift_c
                    )
                    kid -= penalty[a]
                    rank_kid = _rank(kid, a, rr, cc, shape_r, shape_c, span)
                    heapq.heappush(heap, (rank_kid, level - 1, a, rr, cc))
                    evaluated += 1


@numba.njit(nogil=True, cache=True)
def _dive(
    levels: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    penalty: np.ndarray,
    node: tuple[int, int, int, int],
    shape: tuple[int, int],
    evaluated: int,
) -> tuple[int, int, int, int, int]:
    """The leaf reached from ``node`` (level, angle, row, col) by taking the best child
    (highest bound, then lowest key) at every level, as ``bnb_search`` returns it."""
    level, a, r, c = node
    size, (shape_r, shape_c) = 1 << (levels.shape[0] - 1), shape
    shift_r, shift_c = size - (shape_r - 1) // 2, size - (shape_c - 1) // 2
    span = rows.shape[0] * shape_r * shape_c
    best_rank = 0
    while level > 0:
        half, best_rank, best_r, best_c = 1 << (level - 1), 1 << 62, r, c
        for dr in (0, half):
            for dc in (0, half):
                rr, cc = r + dr, c + dc
                if rr < shape_r and cc < shape_c:
                    kid = _score(levels[level - 1], rows, cols, a, rr + shift_r, cc + shift_c)
                    rank_kid = _rank(kid - penalty[a], a, rr, cc, shape_r, shape_c, span)
                    evaluated += 1
                    if rank_kid < best_rank:
                        best_rank, best_r, best_c = rank_kid, rr, cc
        level, r, c = level - 1, best_r, best_c
    return a, r, c, (-best_rank) // span, evaluated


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
    if offsets_rc.shape[0] == 0:
        return sums
    low = (offsets_rc[:, 0].min(), offsets_rc[:, 1].min())
    high = (offsets_rc[:, 0].max(), offsets_rc[:, 1].max())
    points = _partition(rows, cols, low, high, (n_rows, n_cols))
    flat = values.reshape(n_rows * n_cols)
    for a in range(rows.shape[0]):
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
