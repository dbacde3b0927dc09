"""Loop-closure proposals (paper 4.1): where might the new node connect to the graph?

Two proposal distributions, both over independent candidate edges (eqs. 6a, 9a):
- distance-based (eqs. 6–8): p(edge k–j) = E_d[1 / (1 + γ d²)] with d folded-normal from
  the linearized distance between the two Gaussian positions;
- semantic (eqs. 9–10): the cosine similarity of the two nodes' label evidence, divided
  for labels many nodes carry (hallways) so that rare labels (the gym) propose more.
Each candidate is then checked by scan matching and a Mahalanobis gate
(``core.mapping.loop_closure``); this module only proposes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numba
import numpy as np
from numba import types

from core.se2_kernels import fma

# Quadrature for E[f(d)], d ~ N(mu, sigma²), on a fine grid of standard-normal points (f is
# peaked at 0, which Gauss-Hermite rules fit poorly); f is even, so folding changes nothing
_NORMAL_X = np.linspace(-6.0, 6.0, 241)
_NORMAL_W = np.exp(-0.5 * _NORMAL_X**2)
_NORMAL_W = _NORMAL_W / _NORMAL_W.sum()
_READ_ONLY_2D = types.Array(types.float64, 2, "A", readonly=True)


@dataclass(frozen=True)
class Candidate:
    """A proposed edge between the node ``new`` and an older node ``old``."""

    new: int
    old: int
    kind: Literal["metric", "semantic"]
    probability: float


def world_position_covariances(poses: np.ndarray, covariances: np.ndarray) -> np.ndarray:
    """xy covariances in the world frame from GTSAM's body-frame ones: (n,3,3) -> (n,2,2);
    R @ C[:2, :2] @ R.T with R the rotation of each pose's heading."""
    return _world_xy(np.ascontiguousarray(poses), np.ascontiguousarray(covariances))


def distance_probabilities(
    xy_new: np.ndarray, cov_new: np.ndarray, xy_old: np.ndarray, cov_old: np.ndarray, gamma: float
) -> np.ndarray:
    """Eq. 6c–8 for each old node: E[1/(1+γd²)], d the distance between the positions.

    ``xy_*`` are world positions ((2,) and (n,2)); ``cov_*`` world xy covariances. The two
    positions are treated as independent (their correlation along the odometry chain is
    dropped), which widens σ and errs towards proposing.
    """
    mu, sigma = _spread(xy_old - xy_new, cov_old + cov_new)
    return _closeness(mu, sigma, _NORMAL_X, float(gamma)) @ _NORMAL_W


# The two kernels below are numpy expressions, the same floats, without numpy's per-call cost
# (a node calls them once per distinct pose graph, over every old node). numpy's stacked 2x2
# matmul rounds each entry as a chain of fused multiply-adds from 0.0 (this machine's
# OpenBLAS: fma(a_i1, b_1j, fma(a_i0, b_0j, 0.0))); its einsum sums (d_i * C_ij) * d_j for
# i, then j, unfused, from 0.0 (over a single row, in pairs).


@numba.njit(nogil=True, cache=True)
def _world_xy(poses: np.ndarray, covariances: np.ndarray) -> np.ndarray:
    """``rotations @ covariances[:, :2, :2] @ swapaxes(rotations)``, R = [[c, -s], [s, c]]."""
    out = np.empty((poses.shape[0], 2, 2))
    for n in range(poses.shape[0]):
        c, s = np.cos(poses[n, 2]), np.sin(poses[n, 2])
        cov = covariances[n]
        # rc = R @ C[:2, :2]
        rc00 = fma(-s, cov[1, 0], fma(c, cov[0, 0], 0.0))
        rc01 = fma(-s, cov[1, 1], fma(c, cov[0, 1], 0.0))
        rc10 = fma(c, cov[1, 0], fma(s, cov[0, 0], 0.0))
        rc11 = fma(c, cov[1, 1], fma(s, cov[0, 1], 0.0))
        # rc @ R.T, (R.T)[k, j] = R[j, k]
        out[n, 0, 0] = fma(rc01, -s, fma(rc00, c, 0.0))
        out[n, 0, 1] = fma(rc01, c, fma(rc00, s, 0.0))
        out[n, 1, 0] = fma(rc11, -s, fma(rc10, c, 0.0))
        out[n, 1, 1] = fma(rc11, c, fma(rc10, s, 0.0))
    return out


@numba.njit(nogil=True, cache=True)
def _spread(delta: np.ndarray, combined: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distance ``mu = norm(delta, axis=1)`` and its standard deviation along the
    direction (``sqrt(einsum("ni,nij,nj->n", u, combined, u))``, u = delta / mu, or (1, 0)
    where mu <= 1e-9)."""
    mu, sigma = np.empty(delta.shape[0]), np.empty(delta.shape[0])
    for n in range(delta.shape[0]):
        dx, dy = delta[n, 0], delta[n, 1]
        mu[n] = np.sqrt(dx * dx + dy * dy)
        u = (dx / mu[n], dy / mu[n]) if mu[n] > 1e-9 else (1.0, 0.0)
        t00, t01 = (u[0] * combined[n, 0, 0]) * u[0], (u[0] * combined[n, 0, 1]) * u[1]
        t10, t11 = (u[1] * combined[n, 1, 0]) * u[0], (u[1] * combined[n, 1, 1]) * u[1]
        if delta.shape[0] == 1:  # einsum's loop over one row adds its four terms in pairs
            sigma[n] = np.sqrt((t00 + t01) + (t10 + t11))
        else:
            sigma[n] = np.sqrt(((0.0 + t00) + t01) + t10 + t11)
    return mu, sigma


# error_model="numpy": a float division is IEEE's, without Python's check for a zero divisor
# (never zero here: 1 + γd² >= 1), so the loop vectorises (about twice as fast, same floats)
@numba.njit(nogil=True, cache=True, error_model="numpy")
def _closeness(mu: np.ndarray, sigma: np.ndarray, x: np.ndarray, gamma: float) -> np.ndarray:
    """1 / (1 + γ d²) (n, k) at the quadrature's distances d = mu + sigma x: numpy's
    ``1.0 / (1.0 + gamma * d**2)`` (``d**2`` is ``d * d``) in one pass, the same floats."""
    out = np.empty((mu.shape[0], x.shape[0]))
    for i in range(mu.shape[0]):
        m, s = mu[i], sigma[i]
        for k in range(x.shape[0]):
            d = m + s * x[k]
            out[i, k] = 1.0 / (1.0 + gamma * (d * d))
    return out


def label_weights(evidence: np.ndarray, penalty: float) -> np.ndarray:
    """Per-label factor 1 / (1 + penalty * share of informative nodes whose top label it is)."""
    if evidence.size == 0:
        return np.ones(evidence.shape[1])
    return _label_weights(np.asarray(evidence, dtype=np.float64), float(penalty))


@numba.njit(types.float64[::1](_READ_ONLY_2D, types.float64), cache=True, nogil=True)
def _label_weights(evidence: np.ndarray, penalty: float) -> np.ndarray:
    """numpy's ``informative = evidence.max(axis=1) > 0``, ``tops = argmax(evidence[informative],
    axis=1)`` (the first largest), ``share = bincount(tops) / informative.sum()`` and
    ``1 / (1 + penalty * share)`` (ones without an informative node): no sums, the same floats;
    per particle and node, about 25 µs in numpy. A row with a NaN is not informative (its max)."""
    labels = evidence.shape[1]
    counts = np.zeros(labels, dtype=np.int64)
    informative = 0
    for n in range(evidence.shape[0]):
        top, best, has_nan = 0, evidence[n, 0], math.isnan(evidence[n, 0])
        for k in range(1, labels):
            value = evidence[n, k]
            has_nan = has_nan or math.isnan(value)
            if value > best:
                top, best = k, value
        if best > 0.0 and not has_nan:
            counts[top] += 1
            informative += 1
    weights = np.ones(labels)
    if informative > 0:
        for k in range(labels):
            weights[k] = 1.0 / (1.0 + penalty * (counts[k] / informative))
    return weights


def semantic_probabilities(evidence: np.ndarray, node: int, weights: np.ndarray) -> np.ndarray:
    """Eq. 9c with uniform saliency: weighted cosine similarity of label evidence, times
    how much evidence each of the two nodes has (up to one full observation).

    ``evidence`` is the Dirichlet counts above the prior, shape (nodes, labels); a node
    without evidence (uniform distribution) scores 0 and is never proposed. The strength
    factor keeps the thin label smear of an allocentric grounding (Δα of a few hundredths
    on many nodes) from proposing as strongly as a label heard there.
    """
    root = np.sqrt(weights)
    a = evidence[node] * root
    b = evidence * root[None, :]
    norms = np.linalg.norm(b, axis=1) * np.linalg.norm(a)
    scores = np.divide(b @ a, norms, out=np.zeros(len(evidence)), where=norms > 0)
    strength = np.minimum(evidence.sum(axis=1), 1.0)
    return np.clip(scores * strength * strength[node], 0.0, 1.0)


def sample_edges(
    probabilities: np.ndarray, eligible: np.ndarray, limit: int, rng: np.random.Generator
) -> np.ndarray:
    """Independent Bernoulli draws per eligible node; at most ``limit``, likeliest first."""
    draws = rng.random(len(probabilities))
    p, mask = np.asarray(probabilities, dtype=np.float64), np.asarray(eligible, dtype=np.bool_)
    if mask.shape != p.shape:
        raise ValueError(f"eligible {mask.shape} and probabilities {p.shape} differ in shape")
    return _drawn(draws, p, mask)[:limit]  # numpy's slice (a negative limit drops the last)


_VECTOR = types.Array(types.float64, 1, "A", readonly=True)
_MASK = types.Array(types.boolean, 1, "A", readonly=True)


@numba.njit(types.int64[::1](_VECTOR, _VECTOR, _MASK), cache=True, nogil=True)
def _drawn(draws: np.ndarray, p: np.ndarray, eligible: np.ndarray) -> np.ndarray:
    """numpy's ``chosen = flatnonzero((draws < p) & eligible)`` then
    ``chosen[argsort(-p[chosen], kind="stable")]``: a drawn p exceeds a draw in
    [0, 1), so it is neither NaN nor zero, and the stable order is by p falling, ties by
    index (an insertion sort of the few drawn; about 10 µs of numpy calls per particle)."""
    chosen = np.empty(p.shape[0], dtype=np.int64)
    count = 0
    for k in range(p.shape[0]):
        if draws[k] < p[k] and eligible[k]:
            at = count
            while at > 0 and p[chosen[at - 1]] < p[k]:  # strictly: equal ones keep index order
                chosen[at] = chosen[at - 1]
                at -= 1
            chosen[at] = k
            count += 1
    return chosen[:count].copy()
