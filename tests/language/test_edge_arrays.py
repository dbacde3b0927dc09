"""A grounding graph's edge arrays (``graph_kernels.edge_arrays``) are the ones numpy's
stable sort gave, bit for bit, kept for equal graphs and never written.

``reference_edge_arrays`` is the numpy construction they replace (directed edges i→j and
j→i interleaved, stably sorted by source), checked on the real Stata floor-1 lattice and
on random graphs with self-loops, repeated edges, negative indices and isolated nodes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.evaluation.stata_floor import floor_map
from core.language import graph_kernels
from core.language.graph_kernels import edge_arrays
from core.language.grounding_graph import GroundingGraph


def reference_edge_arrays(xy: np.ndarray, pairs: np.ndarray) -> tuple[np.ndarray, ...]:
    n = len(xy)
    i, j = pairs[:, 0], pairs[:, 1]
    dx, dy = xy[j, 0] - xy[i, 0], xy[j, 1] - xy[i, 1]
    length = list(map(math.hypot, dx.tolist(), dy.tolist()))
    ahead = list(map(math.atan2, dy.tolist(), dx.tolist()))
    back = list(map(math.atan2, (-dy).tolist(), (-dx).tolist()))
    source = np.stack([i, j], axis=1).ravel() % max(n, 1)
    order = np.argsort(source, kind="stable")
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(source, minlength=n)[:n], out=indptr[1:])
    target = (np.stack([j, i], axis=1).ravel() % max(n, 1))[order]
    lengths = np.repeat(np.array(length, dtype=float), 2)[order]
    angles = np.stack([np.array(ahead, dtype=float), np.array(back, dtype=float)], axis=1)
    return indptr, target, lengths, angles.ravel()[order]


def _cases() -> list[tuple[np.ndarray, list[tuple[int, int]]]]:
    rng = np.random.default_rng(8)
    lattice = floor_map(1).graph
    cases = [(lattice.xy_m, list(lattice.edges))]
    for _ in range(50):
        n = int(rng.integers(1, 150))
        xy = np.round(rng.normal(size=(n, 2)) * 10.0, int(rng.integers(0, 3)))
        pairs = [
            (int(a), int(b)) for a, b in rng.integers(-n, n, size=(int(rng.integers(0, 2 * n)), 2))
        ]
        cases.append((xy, pairs + pairs[:3]))  # a few repeated
    return cases


@pytest.mark.parametrize("case", range(51))
def test_edge_arrays_are_the_stable_sorts(case: int) -> None:
    xy, pairs = _cases()[case]
    edges, arrays = edge_arrays(np.ascontiguousarray(xy, dtype=float), pairs)
    expected = reference_edge_arrays(xy, np.array(pairs, dtype=np.int64).reshape(-1, 2))
    assert edges == tuple(pairs) and all(type(v) is int for edge in edges for v in edge)
    for got, want in zip(arrays, expected):
        assert got.dtype == want.dtype and got.tobytes() == want.tobytes()
        assert not got.flags.writeable


def test_equal_graphs_share_their_arrays_and_others_do_not() -> None:
    xy = np.arange(12.0).reshape(6, 2)
    pairs = ((0, 1), (1, 2), (4, 2))
    a, b = GroundingGraph(xy, pairs), GroundingGraph(xy.copy(), list(pairs))
    assert all(x is y for x, y in zip(a.csr, b.csr))
    moved = xy.copy()
    moved[5, 0] += 1e-12
    c = GroundingGraph(moved, pairs)
    assert c.csr[2] is not a.csr[2]
    for _ in range(graph_kernels.EDGE_ARRAYS_KEPT + 1):  # the memo stays bounded
        moved[0, 0] += 1.0
        GroundingGraph(moved, pairs)
    assert len(graph_kernels._kept) == graph_kernels.EDGE_ARRAYS_KEPT
