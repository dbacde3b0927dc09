"""Branch and bound over a max-pooled pyramid: the scan matcher's exact, fast search.

Hess et al. 2016: a node (angle, row, col) at level h covers the 2^h x 2^h window cells
starting at (row, col) of that angle, and its pooled sum bounds every pose it covers. A
node that cannot beat the best pose found so far is pruned. The result is the optimum of
the exhaustive search, ties included: the lowest (angle, row, col) among equal sums.

An optional per-angle penalty (a heading prior's negative log, in field-sum units) is taken
off every node of that angle; a node covers one angle, so its bound stays a bound.

The compiled search has a budget (``SEARCH_BUDGET_NODES``): past it, it descends to the
best open node's best leaf instead of proving the optimum, so one search never takes more
than a bounded time however wide its window (corridors' widest coarse loop-closure searches
reach it). A caller that reads only the score of a miss gives a floor: once no open node can
reach it the compiled search stops with a pose below it. The numpy reference has neither.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from core.mapping.match_grids import (
    LikelihoodField,
    PooledPyramid,
    flat_bases,
    pooled_levels,
    pooled_pyramid,
    pooled_sums,
)
from core.mapping.match_kernels import bnb_search

# Nodes a compiled search scores before it stops proving the optimum (about 0.1-0.2 s on
# this machine). At 10 particles the most any search scored was 2,213 on campus_large and
# 15,419 on mit_csail (seed 0; front-end and loop-closure searches).
SEARCH_BUDGET_NODES = 50_000
NO_FLOOR = -(1 << 62)  # the compiled search's floor when every pose is of use


class Optimum(NamedTuple):
    """The best pose of a search, as window indices, its field sum and the poses scored."""

    angle: int
    row: int
    col: int
    best_sum: int
    evaluated: int


class _Search:
    """One branch-and-bound run: the pyramid, per-angle point indices, a node counter.

    A node's key, (angle * n_rows + row) * n_cols + col, is the lowest key of the poses it
    covers.
    """

    def __init__(
        self,
        pyramid: PooledPyramid,
        bases: np.ndarray,
        shape: tuple[int, int],
        penalty: np.ndarray,
    ):
        self.pyramid, self.bases, self.shape, self.evaluated = pyramid, bases, shape, 0
        self.penalty = penalty

    def bound(self, level: int, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(sums, keys) of nodes (k, 3); sums are exact scores at level 0."""
        self.evaluated += len(nodes)
        offsets = nodes[:, 1] * self.pyramid.stride + nodes[:, 2]
        sums = pooled_sums(self.pyramid, level, self.bases, nodes[:, 0], offsets)
        sums -= self.penalty[nodes[:, 0]]
        keys = (nodes[:, 0] * self.shape[0] + nodes[:, 1]) * self.shape[1] + nodes[:, 2]
        return sums, keys

    def children(self, level: int, nodes: np.ndarray) -> np.ndarray:
        """The level-1 nodes inside the window covered by nodes (k, 3) at ``level``."""
        half = 1 << (level - 1)
        steps = np.array([[0, 0, 0], [0, 0, half], [0, half, 0], [0, half, half]])
        kids = (nodes[:, None, :] + steps[None, :, :]).reshape(-1, 3)
        inside = (kids[:, 1] < self.shape[0]) & (kids[:, 2] < self.shape[1])
        return kids[inside]

    def descend(self, level: int, node: np.ndarray) -> tuple[int, int, np.ndarray]:
        """Greedy dive to a leaf, best child first: (sum, key, leaf) of a real pose."""
        if level == 0:
            sums, keys = self.bound(0, node[None, :])
            return int(sums[0]), int(keys[0]), node
        kids = self.children(level, node[None, :])
        sums, keys = self.bound(level - 1, kids)
        best = _best(sums, keys)
        if level == 1:
            return int(sums[best]), int(keys[best]), kids[best]
        return self.descend(level - 1, kids[best])


def _best(sums: np.ndarray, keys: np.ndarray) -> int:
    """Index of the highest sum, lowest key among equal sums."""
    tied = np.flatnonzero(sums == sums.max())
    return int(tied[np.argmin(keys[tied])])


def _beats(sums: np.ndarray, keys: np.ndarray, best_sum: int, best_key: int) -> np.ndarray:
    """Which (sum, key) pairs would win over the incumbent under the tie rule."""
    return (sums > best_sum) | ((sums == best_sum) & (keys < best_key))


def _roots(n_angles: int, shape: tuple[int, int], top: int) -> np.ndarray:
    """Nodes (k, 3) tiling every angle's window with top-level 2^top x 2^top squares."""
    size = 1 << top
    grid = np.meshgrid(
        np.arange(n_angles),
        np.arange(0, shape[0], size),
        np.arange(0, shape[1], size),
        indexing="ij",
    )
    return np.stack([g.ravel() for g in grid], axis=1)


def branch_and_bound(
    field: LikelihoodField,
    rows: np.ndarray,
    cols: np.ndarray,
    half_rc: tuple[int, int],
    max_level: int,
    angle_penalty: np.ndarray | None = None,
    compiled: bool = True,
    levels: Callable[[int], np.ndarray] | None = None,
    budget: int = SEARCH_BUDGET_NODES,
    floor: int | None = None,
) -> Optimum:
    """The exhaustive search's optimum over the window of +-half_rc cells at every angle.

    ``rows, cols (n_angles, n_points)`` are the query points' field cells at offset zero;
    ``angle_penalty (n_angles,)``, integers >= 0, is subtracted from every sum at that angle
    (``best_sum`` is the penalized sum).
    Level by level, every node whose bound could still beat the incumbent is expanded in
    one vectorized batch; before each level a greedy dive from the most promising node
    tightens the incumbent, as Hess et al.'s depth-first best-child order would.
    ``compiled``: the same optimum from the compiled depth-first search
    (``match_kernels.bnb_search``; ``evaluated`` then counts its nodes) over the pyramid
    ``levels(top)`` gives (a memo's), else ``pooled_levels(field, top)``; past ``budget``
    nodes it returns the best open node's best leaf (the module's docstring); given a
    ``floor`` (a penalized sum), once no open node can reach it, a leaf below it (a miss).
    """
    shape = (2 * half_rc[0] + 1, 2 * half_rc[1] + 1)
    top = min(max_level, max(0, math.ceil(math.log2(max(shape)))))
    penalty = np.zeros(rows.shape[0], dtype=np.int64) if angle_penalty is None else angle_penalty
    if compiled:
        grids = np.ascontiguousarray(pooled_levels(field, top) if levels is None else levels(top))
        rows, cols = np.ascontiguousarray(rows, np.int64), np.ascontiguousarray(cols, np.int64)
        lowest = NO_FLOOR if floor is None else floor
        found = bnb_search(
            grids, rows, cols, penalty.astype(np.int64, copy=False), *half_rc, top, budget, lowest
        )
        return Optimum(*(int(v) for v in found))
    pyramid = pooled_pyramid(field, half_rc, top)
    search = _Search(pyramid, flat_bases(pyramid, rows, cols), shape, penalty)
    nodes = _roots(rows.shape[0], shape, top)
    best_sum, best_key, best_leaf = -1, -1, nodes[0]
    sums, keys = search.bound(top, nodes)
    for level in range(top, -1, -1):
        alive = _beats(sums, keys, best_sum, best_key)
        nodes, sums, keys = nodes[alive], sums[alive], keys[alive]
        if len(nodes) == 0:
            break
        dive_sum, dive_key, dive_leaf = search.descend(level, nodes[_best(sums, keys)])
        if _beats(np.array([dive_sum]), np.array([dive_key]), best_sum, best_key)[0]:
            best_sum, best_key, best_leaf = dive_sum, dive_key, dive_leaf
        if level == 0:
            break
        nodes = search.children(level, nodes[_beats(sums, keys, best_sum, best_key)])
        sums, keys = search.bound(level - 1, nodes)
    leaf = [int(v) for v in best_leaf]
    return Optimum(leaf[0], leaf[1], leaf[2], best_sum, search.evaluated)
