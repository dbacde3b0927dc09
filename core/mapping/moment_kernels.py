"""Compiled parts of the match covariance (``match_covariance``; numba, cached to disk).

* ``covariance_surface``: the exponents (score - best) / temperature of the poses around a
  match's optimum and those poses, from the query points in one pass (their cells, the
  window sums, the scores), instead of a dozen numpy calls on small arrays.
* ``centred_weighted``: the poses less their weighted mean and those times their weights,
  the two (567, 3) operands of the spread's product; numpy broadcasts a row of 3 at a
  time there (about 9 us each).

Element-wise IEEE operations in numpy's order (the tests compare both paths bit for bit);
the transcendental functions stay numpy's (cos, sin and exp may be its own SIMD code on
some machines, not libm's), and so do the weighted mean and the spread (BLAS products),
over arrays allocated by numpy and laid out as before, so their sums run in the same order.
"""

from __future__ import annotations

import numba
import numpy as np

from core.mapping.cell_kernels import cells_of_points, window_sums


@numba.njit(nogil=True, cache=True)
def covariance_surface(
    values: np.ndarray,
    points: np.ndarray,
    cos_sin: tuple[np.ndarray, np.ndarray],
    shift_xy: tuple[float, float],
    d_theta: np.ndarray,
    resolution_m: float,
    offsets_rc: np.ndarray,
    norm_temperature: tuple[int, float],
    out: tuple[np.ndarray, np.ndarray],
) -> None:
    """``match_covariance``'s exponents and poses in one pass, numpy's float operations in
    its order: points (n, 2) rotated by the angles of ``cos_sin`` (each (angles,): the
    optimum's heading plus d_theta (angles,)) and shifted by ``shift_xy`` (the optimum
    less the field's origin, m), scored at each cell offset (k, 2) of the grid ``values``;
    ``out`` = (exponents (angles * k,): (score - best) / temperature, score = sum / norm;
    poses (angles * k, 3): (dc * res, dr * res, d_theta)), angle-major."""
    (cos_t, sin_t), (shift_x, shift_y) = cos_sin, shift_xy
    rows, cols = cells_of_points(cos_t, sin_t, points, shift_x, shift_y, resolution_m)
    sums = window_sums(values, rows, cols, offsets_rc)
    (norm, temperature), (exponents, poses) = norm_temperature, out
    n_offsets, best = offsets_rc.shape[0], -np.inf
    for a in range(sums.shape[0]):
        for k in range(n_offsets):
            best = max(best, np.float64(sums[a, k]) / np.float64(norm))
    for a in range(sums.shape[0]):
        for k in range(n_offsets):
            i = a * n_offsets + k
            exponents[i] = (np.float64(sums[a, k]) / np.float64(norm) - best) / temperature
            poses[i, 0] = np.float64(offsets_rc[k, 1]) * resolution_m
            poses[i, 1] = np.float64(offsets_rc[k, 0]) * resolution_m
            poses[i, 2] = d_theta[a]


@numba.njit(nogil=True, cache=True)
def centred_weighted(
    samples: np.ndarray, mean: np.ndarray, weights: np.ndarray, out: tuple[np.ndarray, np.ndarray]
) -> None:
    """``out`` = (samples - mean, (samples - mean) * weights[:, None]): samples (k, 3),
    mean (3,), weights (k,); both outputs (k, 3)."""
    centred, weighted = out
    for i in range(samples.shape[0]):
        for j in range(samples.shape[1]):
            centred[i, j] = samples[i, j] - mean[j]
            weighted[i, j] = centred[i, j] * weights[i]
