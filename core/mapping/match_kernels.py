"""Compiled branch and bound of the scan matcher (numba, cached to disk, GIL released).

``bnb_search`` is Hess et al.'s depth-first branch and bound over the max-pooled pyramid
(``match_grids.pooled_levels``), best child first, pruning every node that cannot beat the
incumbent under the tie rule (higher sum, else lower (angle, row, col) key). Its result is
the exhaustive search's optimum, ties included. The roots are scored with bounds checks;
an angle's points are sorted (``cell_kernels.sort_angle``) only when one of its nodes is
first expanded (on offices about half the angles ever are), and a node's children are
scored together, in one pass over those points (their reads are near one another). The
sums are integers, so every bound is the same whatever the order. The point cells, the
window sums and the likelihood field are in ``cell_kernels`` and ``field_kernels``.

The numpy versions in ``match_grids`` and ``branch_and_bound`` stay as the reference
(``MatcherSettings.kernels = "numpy"``); tests check both agree bit for bit. numba caches
the machine code next to this file, or in the user's cache dir when the package is
read-only (``NUMBA_CACHE_DIR`` overrides both).
"""

from __future__ import annotations

import numba
import numpy as np

from core.mapping.cell_kernels import sort_angle, unsorted_points


def frozen_view(array: np.ndarray) -> np.ndarray:
    """A read-only view: numba compiles (and loads from its cache) one machine code per
    argument type, writable and read-only arrays being two; kernels take one kind."""
    view = array.view()
    view.flags.writeable = False
    return view


@numba.njit(nogil=True, cache=True)
def _score(level: np.ndarray, rows: np.ndarray, cols: np.ndarray, a: int, dr: int, dc: int) -> int:
    """Sum over points of level[rows[a] + dr, cols[a] + dc], 0 off the grid: without
    branches (a read off the grid reads cell 0 and adds nothing), a quarter faster."""
    n_rows, n_cols = level.shape
    flat = level.reshape(n_rows * n_cols)
    total = 0
    for p in range(rows.shape[1]):
        r, c = rows[a, p] + dr, cols[a, p] + dc
        inside = (r >= 0) & (r < n_rows) & (c >= 0) & (c < n_cols)
        value = flat[np.uint64(r * n_cols + c if inside else 0)]  # unsigned: no wraparound
        total += value if inside else 0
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
    floor: int,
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
    Once the best open node's bound is below ``floor`` (a penalized sum the caller has no
    use for), no pose can reach it: the search descends the same way and returns a leaf
    below ``floor`` (a miss). An optimum at or above ``floor`` is found as without it, with
    the same nodes scored.
    """
    n_angles, size = rows.shape[0], 1 << top
    shape_r, shape_c = 2 * half_r + 1, 2 * half_c + 1
    shift_r, shift_c = size - half_r, size - half_c  # window index -> level cell offset
    span = n_angles * shape_r * shape_c  # keys are below this
    grid = (levels.shape[1], levels.shape[2])
    flat = levels.reshape((levels.shape[0], grid[0] * grid[1]))
    far = (shape_r - 1 + shift_r, shape_c - 1 + shift_c)
    points = unsorted_points(n_angles, rows.shape[1])
    n_roots = n_angles * ((shape_r + size - 1) // size) * ((shape_c + size - 1) // size)
    heap, n_open = np.empty(max(4 * n_roots, 64), dtype=np.int64), 0
    for a in range(n_angles):
        for r in range(0, shape_r, size):
            for c in range(0, shape_c, size):
                bound = _score(levels[top], rows, cols, a, r + shift_r, c + shift_c) - penalty[a]
                heap[n_open] = _entry(_rank(bound, a, r, c, shape_r, shape_c, span), top)
                n_open += 1
    evaluated = n_open
    for k in range(n_open // 2 - 1, -1, -1):
        _sift_down(heap, n_open, k)
    while True:
        rank, level = heap[0] >> _LEVEL_BITS, heap[0] & _LEVEL_MASK
        n_open -= 1
        heap[0] = heap[n_open]
        _sift_down(heap, n_open, 0)
        key = span - 1 - (-rank) % span
        a, r, c = key // (shape_r * shape_c), (key // shape_c) % shape_r, key % shape_c
        if level == 0:
            best_sum = (-rank) // span
            return a, r, c, best_sum, evaluated
        if evaluated >= budget or (-rank) // span < floor:
            return _dive(
                levels, rows, cols, penalty, (level, a, r, c), (shape_r, shape_c), evaluated
            )
        if points[1][a] < 0:
            sort_angle(rows, cols, a, (shift_r, shift_c), far, grid, points)
        half = 1 << (level - 1)
        below, right = r + half < shape_r, c + half < shape_c
        grids = (levels[level - 1], flat[level - 1])
        kids = _children(grids, points, a, (r + shift_r, c + shift_c, half), below, right)
        if n_open + 4 > heap.shape[0]:
            heap = np.concatenate((heap, np.empty(heap.shape[0], dtype=np.int64)))
        for k in range(4):
            if (k < 2 or below) and (k % 2 == 0 or right):
                rr, cc = r + (k >> 1) * half, c + (k & 1) * half
                rank_kid = _rank(kids[k] - penalty[a], a, rr, cc, shape_r, shape_c, span)
                heap[n_open] = _entry(rank_kid, level - 1)
                _sift_up(heap, n_open)
                n_open += 1
                evaluated += 1


# A heap entry is one int64, rank * 2^_LEVEL_BITS + level: ordered as the pair (rank,
# level) (levels are below 2^_LEVEL_BITS, ranks at most about 2^40), so the pops are those
# of heapq over (rank, level, angle, row, col) tuples (the rank holds the key, entries are
# distinct), without a list of tuples: about 15 % of a search's time on intel.
_LEVEL_BITS = 6
_LEVEL_MASK = (1 << _LEVEL_BITS) - 1


@numba.njit(nogil=True, cache=True, inline="always")
def _entry(rank: int, level: int) -> int:
    return (rank << _LEVEL_BITS) | level


@numba.njit(nogil=True, cache=True)
def _sift_up(heap: np.ndarray, k: int) -> None:
    """Move the entry at k up to its place in the min-heap heap[:k + 1]."""
    item = heap[k]
    while k > 0:
        parent = (k - 1) >> 1
        if heap[parent] <= item:
            break
        heap[k] = heap[parent]
        k = parent
    heap[k] = item


@numba.njit(nogil=True, cache=True)
def _sift_down(heap: np.ndarray, n: int, k: int) -> None:
    """Move the entry at k down to its place in the min-heap heap[:n]."""
    item = heap[k]
    while True:
        child = 2 * k + 1
        if child >= n:
            break
        if child + 1 < n and heap[child + 1] < heap[child]:
            child += 1
        if item <= heap[child]:
            break
        heap[k] = heap[child]
        k = child
    heap[k] = item


@numba.njit(nogil=True, cache=True, inline="always")
def _children(
    grids: tuple[np.ndarray, np.ndarray],
    sorted_points: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    a: int,
    cell: tuple[int, int, int],
    below: bool,
    right: bool,
) -> tuple[int, int, int, int]:
    """The sums at angle ``a`` of a node's four children on the level below it (``grids``:
    the level and the level raveled), at level cells ``cell`` (row, col, half) = (r, c),
    (r, c + half), (r + half, c), (r + half, c + half), in one pass over the sorted points
    (inlined: a call per expansion measured 8 % of a search); 0 for a child not ``below``
    or not to the ``right`` inside the window (its reads could leave the grid)."""
    (grid, flat), (bases, n_in, edge_rc, n_edge) = grids, sorted_points
    (r0, c0, half), (n_rows, n_cols) = cell, grid.shape
    base, down = r0 * n_cols + c0, half * n_cols
    # unsigned indices (never negative here): numba then skips its wraparound arithmetic
    u_right, u_down, u_both = np.uint64(half), np.uint64(down), np.uint64(down + half)
    s00, s01, s10, s11 = 0, 0, 0, 0
    for p in range(n_in[a]):
        i = np.uint64(bases[a, p] + base)
        s00 += flat[i]
        if right:
            s01 += flat[i + u_right]
        if below:
            s10 += flat[i + u_down]
            if right:
                s11 += flat[i + u_both]
    for p in range(n_edge[a]):
        er, ec = edge_rc[0, a, p] + r0, edge_rc[1, a, p] + c0
        for k in range(4):
            rr, cc = er + (k >> 1) * half, ec + (k & 1) * half
            if 0 <= rr < n_rows and 0 <= cc < n_cols and (k < 2 or below) and (k % 2 == 0 or right):
                if k == 0:
                    s00 += grid[rr, cc]
                elif k == 1:
                    s01 += grid[rr, cc]
                elif k == 2:
                    s10 += grid[rr, cc]
                else:
                    s11 += grid[rr, cc]
    return s00, s01, s10, s11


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
