"""Compiled shortest paths of a grounding graph (numba, cached to disk, GIL released).

``dijkstra`` is ``grounding_graph.shortest_path_tree``'s Dijkstra over the graph's edge
arrays (``GroundingGraph.csr``), ``dijkstra_many`` the same from several sources at once
(``shortest_path_forest``), and ``multi_source_dist`` the distance from the nearest
of several sources (``relation_geometry``). Both keep the reference's order of work: nodes
leave the queue by (distance, index), the least first, and a node's distance, predecessor,
first step and turning change only on a strictly shorter path, so ties resolve as they
did. The float operations are the reference's (one ``+`` per edge, the wrap of
``core.se2.wrap_angle``), so every array is the same to the bit; the graph tests check
that on random graphs.

``edge_arrays`` builds those edge arrays (``GroundingGraph.csr``) and keeps the newest few
by what they are made of (the positions' and edges' bytes): a particle's queued
descriptions ground on one graph in a row, and particles sharing poses on one graph too.
"""

from __future__ import annotations

import itertools
import math
import threading
from collections.abc import Iterable

import numba
import numpy as np

_TWO_PI = 2.0 * math.pi
EDGE_ARRAYS_KEPT = 16  # graphs whose edge arrays are kept (a node asks for a few at a time)
EdgeArrays = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
_kept: dict[tuple[bytes, bytes], tuple[tuple[tuple[int, int], ...], EdgeArrays]] = {}
_kept_lock = threading.Lock()  # sessions map in threads of one process


@numba.njit(nogil=True, cache=True)
def _wrap(theta: float) -> float:
    """``core.se2.wrap_angle`` of a scalar: the same float64 operations."""
    scalar = (theta + math.pi) % _TWO_PI - math.pi
    return scalar - _TWO_PI if scalar >= math.pi else scalar


@numba.njit(nogil=True, cache=True)
def _less(d_a: float, n_a: int, d_b: float, n_b: int) -> bool:
    return d_a < d_b or (d_a == d_b and n_a < n_b)


@numba.njit(nogil=True, cache=True)
def _push(heap_d: np.ndarray, heap_n: np.ndarray, size: int, d: float, n: int) -> int:
    """Push (d, n) on the binary min-heap of ``size`` entries; the new size."""
    k = size
    while k > 0:
        parent = (k - 1) >> 1
        if not _less(d, n, heap_d[parent], heap_n[parent]):
            break
        heap_d[k], heap_n[k] = heap_d[parent], heap_n[parent]
        k = parent
    heap_d[k], heap_n[k] = d, n
    return size + 1


@numba.njit(nogil=True, cache=True)
def _pop(heap_d: np.ndarray, heap_n: np.ndarray, size: int) -> tuple[float, int, int]:
    """(d, n) of the least entry, removed, and the new size."""
    d, n = heap_d[0], heap_n[0]
    size -= 1
    last_d, last_n = heap_d[size], heap_n[size]
    k = 0
    while True:
        child = 2 * k + 1
        if child >= size:
            break
        if child + 1 < size and _less(
            heap_d[child + 1], heap_n[child + 1], heap_d[child], heap_n[child]
        ):
            child += 1
        if not _less(heap_d[child], heap_n[child], last_d, last_n):
            break
        heap_d[k], heap_n[k] = heap_d[child], heap_n[child]
        k = child
    heap_d[k], heap_n[k] = last_d, last_n
    return d, n, size


@numba.njit(nogil=True, cache=True)
def dijkstra(
    indptr: np.ndarray, target: np.ndarray, length: np.ndarray, angle: np.ndarray, source: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(dist, prev, first, turn) from ``source``, as ``shortest_path_tree`` defines them,
    over edges ``indptr (n + 1,)``, ``target, length, angle (2e,)`` (node u's edges are
    ``indptr[u]:indptr[u + 1]``)."""
    n = indptr.shape[0] - 1
    dist = np.full(n, np.inf)
    prev = np.full(n, -1, dtype=np.int64)
    first = np.full(n, -1, dtype=np.int64)
    turn, arrive = np.zeros(n), np.zeros(n)
    done = np.zeros(n, dtype=np.bool_)
    heap_d, heap_n = np.empty(target.shape[0] + 1), np.empty(target.shape[0] + 1, np.int64)
    dist[source] = 0.0
    size = _push(heap_d, heap_n, 0, 0.0, source)
    while size > 0:
        d, u, size = _pop(heap_d, heap_n, size)
        if done[u]:
            continue
        done[u] = True
        for k in range(indptr[u], indptr[u + 1]):
            v = target[k]
            if done[v] or d + length[k] >= dist[v]:
                continue
            dist[v], prev[v], arrive[v] = d + length[k], u, angle[k]
            if u == source:
                first[v], turn[v] = v, 0.0
            else:
                first[v] = first[u]
                turn[v] = turn[u] + abs(_wrap(angle[k] - arrive[u]))
            size = _push(heap_d, heap_n, size, dist[v], v)
    return dist, prev, first, turn


@numba.njit(nogil=True, cache=True)
def dijkstra_many(
    indptr: np.ndarray,
    target: np.ndarray,
    length: np.ndarray,
    angle: np.ndarray,
    sources: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``dijkstra`` from each of ``sources (L,)``: (dist, prev, first, turn) (L, n) each,
    row k the arrays from ``sources[k]``."""
    n, count = indptr.shape[0] - 1, sources.shape[0]
    dist, turn = np.empty((count, n)), np.empty((count, n))
    prev, first = np.empty((count, n), np.int64), np.empty((count, n), np.int64)
    for k in range(count):
        dist[k], prev[k], first[k], turn[k] = dijkstra(indptr, target, length, angle, sources[k])
    return dist, prev, first, turn


@numba.njit(nogil=True, cache=True)
def multi_source_dist(
    indptr: np.ndarray, target: np.ndarray, length: np.ndarray, sources: np.ndarray
) -> np.ndarray:
    """Graph distance (n,) from the nearest of ``sources``: ``relation_geometry``'s
    ``_multi_source_dist`` (stale entries skipped when their distance is above the node's)."""
    n = indptr.shape[0] - 1
    dist = np.full(n, np.inf)
    capacity = target.shape[0] + sources.shape[0] + 1
    heap_d, heap_n = np.empty(capacity), np.empty(capacity, np.int64)
    size = 0
    for s in sources:
        dist[s] = 0.0
    for s in sources:
        size = _push(heap_d, heap_n, size, 0.0, s)
    while size > 0:
        d, u, size = _pop(heap_d, heap_n, size)
        if d > dist[u]:
            continue
        for k in range(indptr[u], indptr[u + 1]):
            v = target[k]
            if d + length[k] < dist[v]:
                dist[v] = d + length[k]
                size = _push(heap_d, heap_n, size, d + length[k], v)
    return dist


@numba.njit(nogil=True, cache=True)
def any_within(xy: np.ndarray, of_xy: np.ndarray, radius_m: float) -> np.ndarray:
    """Per row of ``xy (n, 2)``: whether some row of ``of_xy (m, 2)`` lies within
    ``radius_m``, the distance being sqrt(dx² + dy²) as ``numpy.linalg.norm`` computes it.
    Only the rows of ``of_xy`` within ``radius_m`` in x (and a margin far above rounding:
    a computed distance is never below the computed |dx|) are measured, found by sorting."""
    n, m = xy.shape[0], of_xy.shape[0]
    near = np.zeros(n, dtype=np.bool_)
    order = np.argsort(of_xy[:, 0])
    xs, ys = of_xy[order, 0], of_xy[order, 1]
    for i in range(n):
        x, y = xy[i, 0], xy[i, 1]
        reach = radius_m + 1e-9 * (1.0 + abs(x) + abs(radius_m))
        for k in range(np.searchsorted(xs, x - reach), m):
            if xs[k] > x + reach:
                break
            dx, dy = x - xs[k], y - ys[k]
            if math.sqrt(dx * dx + dy * dy) <= radius_m:
                near[i] = True
                break
    return near


def edge_arrays(
    xy: np.ndarray, edges: Iterable[Iterable[int]]
) -> tuple[tuple[tuple[int, int], ...], EdgeArrays]:
    """The edges as Python int pairs, in order, and (indptr (n + 1,), target, length_m,
    direction_rad (2e,)): node u's edges are ``indptr[u]:indptr[u + 1]``, each edge i-j
    once at i (towards j) and once at j, in the order given. Lengths and directions are
    ``math.hypot`` and ``math.atan2`` of the coordinate differences (numpy's differ in the
    last bit now and then). Read-only arrays, shared by equal graphs (``EDGE_ARRAYS_KEPT``)."""
    pairs = np.fromiter(itertools.chain.from_iterable(edges), dtype=np.int64).reshape(-1, 2)
    key = (xy.tobytes(), pairs.tobytes())
    with _kept_lock:
        known = _kept.pop(key, None)
    if known is None:
        known = tuple(zip(pairs[:, 0].tolist(), pairs[:, 1].tolist())), _edge_arrays(xy, pairs)
    with _kept_lock:
        while len(_kept) >= EDGE_ARRAYS_KEPT:
            del _kept[next(iter(_kept))]
        _kept[key] = known  # the newest last
    return known


def _edge_arrays(xy: np.ndarray, pairs: np.ndarray) -> EdgeArrays:
    n = len(xy)
    dx, dy = (xy[pairs[:, 1], 0] - xy[pairs[:, 0], 0]), (xy[pairs[:, 1], 1] - xy[pairs[:, 0], 1])
    length = np.array(list(map(math.hypot, dx.tolist(), dy.tolist())), dtype=float)
    ahead, back = _directions(dx, dy)
    arrays = _csr(n, pairs % max(n, 1), length, ahead, back)
    for array in arrays:
        array.setflags(write=False)
    return arrays


@numba.njit(nogil=True, cache=True)
def _directions(dx: np.ndarray, dy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``math.atan2(dy, dx)`` and ``math.atan2(-dy, -dx)`` per edge: both are the C
    library's ``atan2`` (``math.hypot`` is not: CPython computes it itself, so lengths stay
    ``math.hypot`` in Python)."""
    ahead, back = np.empty(len(dx)), np.empty(len(dx))
    for k in range(len(dx)):
        ahead[k] = math.atan2(dy[k], dx[k])
        back[k] = math.atan2(-dy[k], -dx[k])
    return ahead, back


@numba.njit(nogil=True, cache=True)
def _csr(
    n: int, pairs: np.ndarray, length: np.ndarray, ahead: np.ndarray, back: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Counting sort of the 2e directed edges by source, stable (edge order kept)."""
    indptr = np.zeros(n + 1, dtype=np.int64)
    for k in range(pairs.shape[0]):
        indptr[pairs[k, 0] + 1] += 1
        indptr[pairs[k, 1] + 1] += 1
    for u in range(n):
        indptr[u + 1] += indptr[u]
    fill = indptr[:-1].copy()
    target = np.empty(2 * pairs.shape[0], dtype=np.int64)
    lengths, angles = np.empty(2 * pairs.shape[0]), np.empty(2 * pairs.shape[0])
    for k in range(pairs.shape[0]):
        i, j = pairs[k, 0], pairs[k, 1]
        target[fill[i]], lengths[fill[i]], angles[fill[i]] = j, length[k], ahead[k]
        fill[i] += 1
        target[fill[j]], lengths[fill[j]], angles[fill[j]] = i, length[k], back[k]
        fill[j] += 1
    return indptr, target, lengths, angles
