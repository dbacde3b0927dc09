"""Every node's marginal covariance at once, from the linearized pose graph (numba).

After a loop closure every older marginal changes. Asking iSAM2 key by key rebuilds each
clique's separator marginal through GTSAM's generic elimination (about 70 µs a key on
intel's 251 nodes). Here the same Gaussian, the information matrix H = AᵀA of the graph's
whitened Jacobians at iSAM2's linearization point (triplets from ``linear_graph``), is
factored once in 3x3 blocks, H = L Lᵀ, in a minimum-degree order of the
nodes, and the blocks of H⁻¹ on the factor's pattern (its diagonal among them) follow from
Takahashi's recursion. The result equals GTSAM's per-key marginals to rounding, not to the
bit (another elimination order): 1e-11 of an entry or less on offices, intel and
campus_large, 8e-9 on killian_court's long open chains. Intel's final graph: 2.6 ms
against 14.1 ms key by key, in one run.
"""

from __future__ import annotations

import numba
import numpy as np

from core.mapping.block_kernels import add_product

# the kernel's tables are dense, n x n (about 9 n² bytes: 81 MB at 3,000 nodes) and set up
# in O(n²); past this size ``PoseGraph`` asks GTSAM key by key instead, whose memory grows
# with the graph's cliques (a memory bound, not a speed crossover: none was measured there)
MAX_NODES = 3000


@numba.njit(cache=True, nogil=True)
def _order(adjacent: np.ndarray) -> np.ndarray:
    """A minimum-degree elimination order of the node graph (ties: the lowest node), and
    the graph's fill: ``adjacent`` (n, n) becomes the filled graph's adjacency."""
    n = adjacent.shape[0]
    done = np.zeros(n, dtype=np.bool_)
    degree = adjacent.sum(axis=1)
    order = np.empty(n, dtype=np.int64)
    neighbours = np.empty(n, dtype=np.int64)
    for step in range(n):
        v, best = -1, n + 1
        for k in range(n):
            if not done[k] and degree[k] < best:
                v, best = k, degree[k]
        order[step], done[v] = v, True
        count = 0
        for u in range(n):
            if adjacent[v, u] and not done[u]:
                neighbours[count], count = u, count + 1
        for x in range(count):  # eliminating v joins its remaining neighbours into a clique
            a = neighbours[x]
            for y in range(count):
                b = neighbours[y]
                if a != b and not adjacent[a, b]:
                    adjacent[a, b] = True
                    degree[a] += 1
            degree[a] -= 1
    return order


@numba.njit(cache=True, nogil=True)
def _row_end(rows: np.ndarray, start: int) -> int:
    """One past the last triplet of ``start``'s row (``rows`` sorted)."""
    end = start
    while end < len(rows) and rows[end] == rows[start]:
        end += 1
    return end


@numba.njit(cache=True, nogil=True)
def chol3(block: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor of a 3x3 symmetric positive definite block."""
    out = np.zeros((3, 3))
    for j in range(3):
        s = block[j, j]
        for k in range(j):
            s -= out[j, k] * out[j, k]
        out[j, j] = np.sqrt(s)
        for i in range(j + 1, 3):
            t = block[i, j]
            for k in range(j):
                t -= out[i, k] * out[j, k]
            out[i, j] = t / out[j, j]
    return out


@numba.njit(cache=True, nogil=True)
def inverse_lower(L: np.ndarray) -> np.ndarray:
    """Inverse of a 3x3 lower-triangular block (numba's np.linalg needs scipy)."""
    out = np.zeros((3, 3))
    for j in range(3):
        out[j, j] = 1.0 / L[j, j]
        for i in range(j + 1, 3):
            t = 0.0
            for k in range(j, i):
                t += L[i, k] * out[k, j]
            out[i, j] = -t / L[i, i]
    return out


# an explicit signature: compiled (or loaded from the cache beside this module) at import,
# never inside a node
@numba.njit("float64[:, :, ::1](int64[::1], int64[::1], float64[::1], int64)", cache=True)
def marginals(rows: np.ndarray, cols: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """Diagonal 3x3 blocks (n, 3, 3) of H⁻¹, H = AᵀA, A (m, 3n) given as triplets sorted by
    row (0-based row, column, value; columns >= 3n, the right-hand side, are skipped)."""
    valid = cols < 3 * n  # the right-hand side's column is not H's
    node, sub = cols // 3, cols % 3
    adjacent = np.zeros((n, n), dtype=np.bool_)
    members = np.empty(len(rows), dtype=np.int64)  # one row's distinct nodes
    start = 0
    while start < len(rows):  # the node graph: nodes that share a row of A
        end = _row_end(rows, start)
        count = 0
        for p in range(start, end):
            if valid[p] and node[p] not in members[:count]:
                members[count], count = node[p], count + 1
        for x in members[:count]:
            for y in members[:count]:
                adjacent[x, y] = x != y
        start = end
    order = _order(adjacent)  # adjacent: now the filled pattern
    position = np.empty(n, dtype=np.int64)
    position[order] = np.arange(n)
    # the factor's blocks: slot[a, b] for a eliminated after b (and a == b), in one array
    slot = -np.ones((n, n), dtype=np.int32)
    count = 0
    for b in range(n):
        slot[b, b], count = count, count + 1
        for a in range(n):
            if adjacent[b, a] and position[a] > position[b]:  # symmetric: b's row
                slot[a, b], count = count, count + 1
    L = np.zeros((count, 3, 3))
    start = 0
    while start < len(rows):  # H = AᵀA into its lower blocks (one term per row an entry)
        end = _row_end(rows, start)
        for p in range(start, end):
            if valid[p]:
                a = node[p]
                for q in range(start, end):
                    if valid[q] and position[a] >= position[node[q]]:
                        L[slot[a, node[q]], sub[p], sub[q]] += values[p] * values[q]
        start = end
    later = np.zeros((n, n), dtype=np.int32)  # per step: its column's nodes, in order
    sizes = np.zeros(n, dtype=np.int64)
    for step in range(n):
        v = order[step]
        for u in order[step + 1 :]:
            if adjacent[v, u]:
                later[step, sizes[step]] = u
                sizes[step] += 1
    # right-looking block Cholesky: L holds the Schur complements, then the factor
    inverses = np.empty((n, 3, 3))
    block = np.empty((3, 3))  # scratch
    for step in range(n):
        v = order[step]
        L[slot[v, v]] = chol3(L[slot[v, v]])
        inverses[v] = inverse_lower(L[slot[v, v]])
        for u in later[step, : sizes[step]]:
            block[:] = L[slot[u, v]]
            L[slot[u, v]] = 0.0
            add_product(L[slot[u, v]], block, inverses[v], 1.0, False, True)  # H_uv L_vv^-T
        for a in later[step, : sizes[step]]:
            for b in later[step, : sizes[step]]:
                if position[b] <= position[a]:
                    add_product(L[slot[a, b]], L[slot[a, v]], L[slot[b, v]], -1.0, False, True)
    # Takahashi: Sigma on the pattern, from the last node back
    S = np.zeros((count, 3, 3))
    W = np.zeros((n, 3, 3))
    out = np.empty((n, 3, 3))
    for step in range(n - 1, -1, -1):
        v = order[step]
        column = later[step, : sizes[step]]
        for i in range(len(column)):  # W_u = L_uv L_vv^-1
            W[i] = 0.0
            add_product(W[i], L[slot[column[i], v]], inverses[v], 1.0, False, False)
        for a in column:  # Sigma_av = -sum_b Sigma_ab W_b
            target = S[slot[a, v]]
            for k in range(len(column)):
                b = column[k]
                if position[a] >= position[b]:
                    add_product(target, S[slot[a, b]], W[k], -1.0, False, False)
                else:
                    add_product(target, S[slot[b, a]], W[k], -1.0, True, False)
        own = block  # the scratch again
        own[:] = 0.0
        add_product(own, inverses[v], inverses[v], 1.0, True, False)
        for i in range(len(column)):
            add_product(own, W[i], S[slot[column[i], v]], -1.0, True, False)
        for r in range(3):
            for c in range(3):
                S[slot[v, v], r, c] = 0.5 * (own[r, c] + own[c, r])
        out[v] = S[slot[v, v]]
    return out
