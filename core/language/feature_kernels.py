"""The grounding features of every (landmark, figure) pair in one compiled pass (numba).

``grounding_features.landmarks_features`` computes the features (L, n, N_FEATURES) of the
path robot → landmark → figure for L landmarks and n figures. Written as numpy over (L, n)
arrays it made some sixty passes over small arrays, each mostly call overhead; here the
pair-wise arithmetic is one loop (``pair_features``). The transcendental functions stay
numpy's (``arctan2``, ``hypot``, ``exp``, ``log1p`` over the (L, n) arrays, computed by
the caller): numpy may evaluate them with its own SIMD code, which a compiled loop would
not match. The loop keeps numpy's float operations in numpy's order, and its semantics
where they matter to the bit: ``clip`` (``_clip``: NaN kept, a -0.0 inside kept), a
sum over a pair of coordinates (``_sum2``: numpy's reduction adds them to 0.0), the
angle wrap of ``core.se2.wrap_angle`` (``graph_kernels._wrap``). The features are the
reference's to the bit (tests/language/test_feature_kernels.py); ``_dot``'s products
(matmul, which may round otherwise) come in computed by numpy.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from core.language.graph_kernels import _wrap

N_FEATURES = 20
_LENGTH_M = 10.0
_MAX_SCALED = 6.0


@numba.njit(nogil=True, cache=True)
def _clip(x: float, low: float, high: float) -> float:
    """``numpy.clip`` of a float64: NaN stays NaN, and a bound replaces x only past it."""
    if x < low:
        x = low
    if x > high:
        x = high
    return x


@numba.njit(nogil=True, cache=True)
def _length(v: float, low: float) -> float:
    """``_assemble``'s ``length``: v / 10 m, NaN as 0, clipped to [low, 6]."""
    scaled = v / _LENGTH_M
    return _clip(scaled if scaled == scaled else 0.0, low, _MAX_SCALED)


@numba.njit(nogil=True, cache=True)
def _sum2(a: float, b: float) -> float:
    """``numpy.sum`` over an axis of two: the pair added to 0.0 (so -0.0 + -0.0 is 0.0)."""
    return 0.0 + a + b


@numba.njit(nogil=True, cache=True)
def pair_features(
    xy: np.ndarray,
    sources: np.ndarray,
    first: np.ndarray,
    turn: np.ndarray,
    dist_lf: np.ndarray,
    angle_out: np.ndarray,
    lf_norm: np.ndarray,
    near: np.ndarray,
    log_after: np.ndarray,
    landmark_rows: np.ndarray,
    figure_rows: np.ndarray,
    robot: int,
) -> np.ndarray:
    """The features (L, n, N_FEATURES) of ``_assemble``, from per-pair arrays (L, n):
    ``first``, ``turn`` and ``dist_lf`` of the landmarks' forest, ``angle_out`` (arctan2
    of the first step out of the landmark), ``lf_norm`` (hypot of figure − landmark),
    ``near`` (exp(-(lf_norm / 4)²)), ``log_after`` (log1p of the capped path after the
    landmark / 2); per landmark ``landmark_rows (L, 9)``: into_l, its cos and sin, d_rl,
    rl_norm, turn_before, u_rl (x, y) and heading · u_rl (0 at the robot's node); per
    figure ``figure_rows (n, 3)``: heading · the unit vector to it, the robot's distance
    to it (inf as 1e3) and how far the way ahead goes past it."""
    count, n = dist_lf.shape
    result = np.empty((count, n, N_FEATURES))
    for k in range(count):
        s = sources[k]
        into_l, into_x, into_y = landmark_rows[k, 0], landmark_rows[k, 1], landmark_rows[k, 2]
        d_rl, rl_norm, turn_before = landmark_rows[k, 3], landmark_rows[k, 4], landmark_rows[k, 5]
        u_x, u_y, heading_l = landmark_rows[k, 6], landmark_rows[k, 7], landmark_rows[k, 8]
        x_l, y_l = xy[s, 0], xy[s, 1]
        c1 = _length(d_rl, 0.0)
        c6 = _length(rl_norm, 0.0)
        c7 = _clip(turn_before / math.pi, 0.0, 4.0)
        for f in range(n):
            out = result[k, f]
            d_lf = dist_lf[k, f]
            d_lf_finite = d_lf if math.isfinite(d_lf) else 1e3
            norm = lf_norm[k, f]
            lf_x, lf_y = xy[f, 0] - x_l, xy[f, 1] - y_l
            scale = norm if norm >= 1e-9 else 1e-9  # numpy.maximum(norm, 1e-9), norm >= 0
            if first[k, f] >= 0:
                after = turn[k, f] + abs(_wrap(angle_out[k, f] - into_l))
            else:
                after = 0.0
            out[0] = 1.0
            out[1] = c1
            out[2] = _length(d_lf, 0.0)
            out[3] = log_after[k, f]
            out[4] = _length(norm, 0.0)
            out[5] = near[k, f]
            out[6] = c6
            out[7] = c7
            out[8] = _clip(after / math.pi, 0.0, 4.0)
            out[9] = _sum2((lf_x / scale) * into_x, (lf_y / scale) * into_y)
            if d_lf_finite > 1e-9:
                out[10] = norm / (d_lf_finite if d_lf_finite >= 1e-9 else 1e-9)
            else:
                out[10] = 1.0
            out[11] = figure_rows[f, 0]
            out[12] = heading_l
            out[13] = _clip(_sum2(lf_x * u_x, lf_y * u_y) / _LENGTH_M, -3.0, 3.0)
            out[14] = _clip(abs(lf_y * u_x - lf_x * u_y) / _LENGTH_M, 0.0, 3.0)
            out[15] = _length(d_rl + d_lf_finite - figure_rows[f, 1], 0.0)
            out[16] = _length(d_lf_finite - d_rl, -_MAX_SCALED)
            out[17] = 1.0 if f == s else 0.0
            out[18] = 1.0 if f == robot else 0.0
            out[19] = _clip(figure_rows[f, 2] / _LENGTH_M, -1.0, 3.0)
    return result
