"""The G³ figure likelihoods of a few figure nodes in one compiled pass, for bounds.

``GroundingModel.figure_likelihoods`` scores every node as the figure through numpy (its
features to the bit, ``feature_kernels``), some hundred array operations per call, however
few nodes matter. The allocentric grounder often needs only to know whether a waiting
description could settle (``core.mapping.settle_bound``), which depends on the few nodes
its rules leave. ``column_likelihoods`` gives their likelihoods from the same shortest-path
trees, the same features (``pair_features``' arithmetic, here with numba's own ``atan2``,
``hypot``, ``exp``, ``log1p``, ``cos``, ``sin`` and ``tanh``, a few ulps from numpy's) and
the same quadratic form, in one loop: the full scoring's numbers up to rounding, not to the
bit. They decide only what a margin far above that rounding decides, and are never stored.
Where a feature's branch (a length against 1e-9 m) is too close to call, the result is NaN
and the caller scores in full.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from core.language.feature_kernels import N_FEATURES, _clip, _length
from core.language.graph_kernels import _wrap

_NEAR_BRANCH = 1e-12  # a length this close to a 1e-9 m branch point may take either branch
_NEAR_EDGE = 1e-9  # a node this close (m) to an edge of the way ahead may fall either side


@numba.njit(nogil=True, cache=True)
def _fragile(length: float) -> bool:
    return abs(length - 1e-9) < _NEAR_BRANCH


@numba.njit(nogil=True, cache=True)
def column_likelihoods(
    xy: np.ndarray,
    robot: int,
    heading: float,
    sources: np.ndarray,
    p_sources: np.ndarray,
    tree: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    robot_dist: np.ndarray,
    way_past: np.ndarray,
    columns: np.ndarray,
    form: tuple[np.ndarray, np.ndarray],
) -> np.ndarray:
    """Σ_l p(l) p(φ=T | figure, l) (m,) for the figure nodes ``columns (m,)`` of a graph
    with positions ``xy (N, 2)``: landmarks ``sources (L,)`` with normalized weights
    ``p_sources``, their forest ``tree`` = (dist, prev, first, turn) (L, N) each, the robot
    tree's ``robot_dist (N,)``, ``way_past_figure (N,)``, and the relation's quadratic form
    ``form`` = (linear (F,), upper (F, F)). NaN when a branch is too close to call."""
    dist, prev, first, turn = tree
    linear, upper = form
    hx, hy = math.cos(heading), math.sin(heading)
    xr, yr = xy[robot, 0], xy[robot, 1]
    result = np.zeros(len(columns))
    x = np.empty(N_FEATURES)
    for k in range(len(sources)):
        s = sources[k]
        xl, yl = xy[s, 0], xy[s, 1]
        if s == robot:
            into_l, turn_before = heading, 0.0
        else:
            f_r, p_r = first[k, robot], prev[k, robot]
            into_l = math.atan2(yl - xy[f_r, 1], xl - xy[f_r, 0])
            out_r = math.atan2(xy[p_r, 1] - yr, xy[p_r, 0] - xr)
            turn_before = turn[k, robot] + abs(_wrap(out_r - heading))
        into_x, into_y = math.cos(into_l), math.sin(into_l)
        rl_norm = math.hypot(xl - xr, yl - yr)
        if _fragile(rl_norm):
            return np.full(len(columns), np.nan)
        if rl_norm > 1e-9:
            ux, uy = (xl - xr) / rl_norm, (yl - yr) / rl_norm
            heading_l = ux * hx + uy * hy
        else:
            ux, uy, heading_l = hx, hy, 0.0
        d_rl = dist[k, robot]
        for c in range(len(columns)):
            f = columns[c]
            d_lf = dist[k, f]
            d_fin = d_lf if math.isfinite(d_lf) else 1e3
            lf_x, lf_y = xy[f, 0] - xl, xy[f, 1] - yl
            norm = math.hypot(lf_x, lf_y)
            rf_x, rf_y = xy[f, 0] - xr, xy[f, 1] - yr
            rf_norm = math.hypot(rf_x, rf_y)
            if _fragile(norm) or _fragile(d_fin) or _fragile(rf_norm):
                return np.full(len(columns), np.nan)
            scale, rf_scale = max(norm, 1e-9), max(rf_norm, 1e-9)
            after = 0.0
            if first[k, f] >= 0:
                g = first[k, f]
                out = math.atan2(xy[g, 1] - yl, xy[g, 0] - xl)
                after = turn[k, f] + abs(_wrap(out - into_l))
            rd = robot_dist[f] if math.isfinite(robot_dist[f]) else 1e3
            x[0] = 1.0
            x[1] = _length(d_rl, 0.0)
            x[2] = _length(d_lf, 0.0)
            x[3] = math.log1p(min(d_fin, 1e3) / 2.0)
            x[4] = _length(norm, 0.0)
            x[5] = math.exp(-((norm / 4.0) ** 2))
            x[6] = _length(rl_norm, 0.0)
            x[7] = _clip(turn_before / math.pi, 0.0, 4.0)
            x[8] = _clip(after / math.pi, 0.0, 4.0)
            x[9] = (lf_x / scale) * into_x + (lf_y / scale) * into_y
            x[10] = norm / d_fin if d_fin > 1e-9 else 1.0
            x[11] = (rf_x / rf_scale) * hx + (rf_y / rf_scale) * hy
            x[12] = heading_l
            x[13] = _clip((lf_x * ux + lf_y * uy) / 10.0, -3.0, 3.0)
            x[14] = _clip(abs(lf_y * ux - lf_x * uy) / 10.0, 0.0, 3.0)
            x[15] = _length(d_rl + d_fin - rd, 0.0)
            x[16] = _length(d_fin - d_rl, -6.0)
            x[17] = 1.0 if f == s else 0.0
            x[18] = 1.0 if f == robot else 0.0
            x[19] = _clip(way_past[f] / 10.0, -1.0, 3.0)
            z = 0.0
            for i in range(N_FEATURES):
                inner = linear[i]
                for j in range(i, N_FEATURES):
                    inner += upper[i, j] * x[j]
                z += x[i] * inner
            result[c] += p_sources[k] * 0.5 * (1.0 + math.tanh(0.5 * z))
    return result


@numba.njit(nogil=True, cache=True)
def way_past(
    xy: np.ndarray, robot: int, heading: float, half_width: float, spread: float, gap: float
) -> tuple[np.ndarray, bool]:
    """``grounding_features.way_past_figure`` (N,) in one pass, up to rounding (its
    distances along the heading are one ``x·cos + y·sin`` here, numpy's matrix product
    there), and whether a node lies too close to one of the way's edges to call (within
    ``_NEAR_EDGE`` of the band's start, its sides or a gap of ``gap``): then the caller
    scores in full. ``half_width``, ``spread``, ``gap``: ``grounding_graph.WAY_*``."""
    n = xy.shape[0]
    hx, hy = math.cos(heading), math.sin(heading)
    along, lateral = np.empty(n), np.empty(n)
    band = np.zeros(n, dtype=np.bool_)
    fragile = False
    for k in range(n):
        ox, oy = xy[k, 0] - xy[robot, 0], xy[k, 1] - xy[robot, 1]
        along[k] = ox * hx + oy * hy
        lateral[k] = abs(ox * hy - oy * hx)
        side = lateral[k] - (half_width + spread * along[k])
        exact = ox == 0.0 and oy == 0.0  # at the robot: 0 along and across, either way
        fragile |= not exact and (abs(along[k]) < _NEAR_EDGE or abs(side) < _NEAR_EDGE)
        band[k] = along[k] >= 0.0 and side <= 0.0
    ahead = np.sort(along[band])
    end, previous = math.inf, 0.0
    for value in ahead:
        fragile |= abs(value - previous - gap) < _NEAR_EDGE
        if value - previous > gap:
            end = previous
            break
        previous = value
    farthest = end if end < math.inf else (ahead[-1] if len(ahead) else 0.0)
    result = np.empty(n)
    for k in range(n):
        aside = max(lateral[k] - (half_width + spread * max(along[k], 0.0)), 0.0)
        result[k] = farthest - along[k] + aside
    return result, fragile
