"""The voxel filter's compiled grouping (numba, cached to disk, GIL released).

``local_maps.voxel_downsample`` keeps one point per occupied voxel, the centroid of its
points, sorted by voxel key. numpy's way is ``np.unique`` (a sort of every point's key)
and ``np.bincount``; here a hash table groups the points in one pass, in first-seen order,
and only the distinct keys are sorted (a radix sort: the keys are distinct, so the order is
``np.argsort``'s, in a fifth of its time). A voxel's sums add its points in input order
from 0.0, as ``np.bincount`` does, so the centroids are the same floats. A caller that
keeps the points' voxels (``voxel_cells``; the front end, whose submap is the same scans
but one from scan to scan) passes them to ``cell_centroids`` instead of dividing again.
``largest_squared_norm`` gives a local map's reach and checks its points are finite in
one pass.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_EMPTY = np.int64(-1)
_HASH_MULTIPLIER = np.uint64(0x9E3779B97F4A7C15)  # Fibonacci hashing


@numba.njit(nogil=True, cache=True)
def voxel_centroids(points: np.ndarray, voxel_m: float) -> np.ndarray:
    """One centroid per occupied voxel of points (n, 2) float64, n > 0, sorted by the key
    floor(x / voxel) * (y cells) + floor(y / voxel) (x-major); (m, 2) float64."""
    return cell_centroids(points, voxel_cells(points, voxel_m))


@numba.njit(nogil=True, cache=True)
def largest_squared_norm(points: np.ndarray) -> float:
    """max(x * x + y * y) over points (n, 2) float64, n > 0, the floats of numpy's
    ``points[:, 0] * points[:, 0] + points[:, 1] * points[:, 1]`` (two products and a sum,
    no fused multiply-add); -1.0 when a coordinate is not finite (infinite or NaN)."""
    largest = 0.0
    for p in range(points.shape[0]):
        x, y = points[p, 0], points[p, 1]
        if not (math.isfinite(x) and math.isfinite(y)):
            return -1.0
        squared = x * x + y * y
        largest = max(largest, squared)
    return largest


@numba.njit(nogil=True, cache=True)
def voxel_cells(points: np.ndarray, voxel_m: float) -> np.ndarray:
    """The voxel (floor(x / voxel), floor(y / voxel)) of each point (n, 2), int64 (n, 2);
    the coordinates read apart first, so the divisions run in vector registers."""
    n = points.shape[0]
    xs, ys = np.empty(n), np.empty(n)
    for i in range(n):
        xs[i], ys[i] = points[i, 0], points[i, 1]
    cells_x, cells_y = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    for i in range(n):
        cells_x[i] = np.int64(np.floor(xs[i] / voxel_m))
        cells_y[i] = np.int64(np.floor(ys[i] / voxel_m))
    cells = np.empty((n, 2), dtype=np.int64)
    for i in range(n):
        cells[i, 0], cells[i, 1] = cells_x[i], cells_y[i]
    return cells


@numba.njit(nogil=True, cache=True)
def voxel_count(points: np.ndarray, voxel_m: float) -> int:
    """How many voxels points (n, 2) float64, n > 0, occupy: the length of
    ``voxel_centroids(points, voxel_m)``, without its sums and sort."""
    cells = voxel_cells(points, voxel_m)
    low_x, low_y, high_y = cells[0, 0], cells[0, 1], cells[0, 1]
    for i in range(cells.shape[0]):
        low_x, low_y = min(low_x, cells[i, 0]), min(low_y, cells[i, 1])
        high_y = max(high_y, cells[i, 1])
    return _group(cells, low_x, low_y, high_y - low_y + 1)[1].shape[0]


@numba.njit(nogil=True, cache=True)
def cell_centroids(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """``voxel_centroids`` of points (n, 2), n > 0, whose voxels ``voxel_cells`` gave."""
    n = points.shape[0]
    low_x, low_y, high_y = cells[0, 0], cells[0, 1], cells[0, 1]
    for i in range(n):
        low_x, low_y = min(low_x, cells[i, 0]), min(low_y, cells[i, 1])
        high_y = max(high_y, cells[i, 1])
    span_y = high_y - low_y + 1
    groups, keys = _group(cells, low_x, low_y, span_y)
    m = keys.shape[0]
    sums, counts = np.zeros((m, 2)), np.zeros(m, dtype=np.int64)
    for i in range(n):
        g = np.uint64(groups[i])  # unsigned (never negative): no wraparound arithmetic
        sums[g, 0] += points[i, 0]
        sums[g, 1] += points[i, 1]
        counts[g] += 1
    order = _distinct_order(keys)
    out = np.empty((m, 2))
    for k in range(m):
        g = order[k]
        out[k, 0] = sums[g, 0] / counts[g]
        out[k, 1] = sums[g, 1] / counts[g]
    return out


@numba.njit(nogil=True, cache=True)
def _distinct_order(keys: np.ndarray) -> np.ndarray:
    """The permutation sorting distinct keys (m,) >= 0 ascending (``np.argsort``'s, the
    keys being distinct): least significant digit first, 8 bits a pass, stable."""
    m = keys.shape[0]
    order, spare = np.arange(m), np.empty(m, dtype=np.int64)
    largest = keys.max() if m else 0
    shift = 0
    while (largest >> shift) > 0:
        counts = np.zeros(257, dtype=np.int64)
        for k in range(m):
            counts[((keys[order[k]] >> shift) & 255) + 1] += 1
        for d in range(256):
            counts[d + 1] += counts[d]
        for k in range(m):
            digit = (keys[order[k]] >> shift) & 255
            spare[counts[digit]] = order[k]
            counts[digit] += 1
        order, spare = spare, order
        shift += 8
    return order


@numba.njit(nogil=True, cache=True)
def _group(cells: np.ndarray, low_x: int, low_y: int, span_y: int) -> tuple[np.ndarray, np.ndarray]:
    """Per point its group (n,) in first-seen order, and each group's key (m,)."""
    n = cells.shape[0]
    bits = 1
    while (1 << bits) < 2 * n:
        bits += 1
    mask, shift = np.uint64((1 << bits) - 1), np.uint64(64 - bits)
    slot_key = np.empty(1 << bits, dtype=np.int64)
    slot_group = np.full(1 << bits, _EMPTY, dtype=np.int64)
    groups, keys = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    m = 0
    for i in range(n):
        key = (cells[i, 0] - low_x) * span_y + (cells[i, 1] - low_y)
        slot = (np.uint64(key) * _HASH_MULTIPLIER) >> shift  # unsigned: no wraparound
        while slot_group[slot] != _EMPTY and slot_key[slot] != key:
            slot = (slot + np.uint64(1)) & mask
        if slot_group[slot] == _EMPTY:
            slot_key[slot], slot_group[slot] = key, m
            keys[m] = key
            m += 1
        groups[i] = slot_group[slot]
    return groups, keys[:m]
