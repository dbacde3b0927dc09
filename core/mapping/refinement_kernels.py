"""The sub-cell refinement's per-point work compiled (numba, cached to disk).

``refinement.refine_pose`` reads the likelihood field between cell centres at every
Gauss-Newton iteration: some twenty numpy operations over the query points per iteration,
ten iterations per refined match. ``bilinear`` does them in one pass with the same float
operations in the same order (``refinement.reference_interpolated`` is the numpy
original; a test checks them bit for bit); the sums and the solve stay numpy's.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(nogil=True, cache=True)
def bilinear(
    values: np.ndarray,
    origin_x: float,
    origin_y: float,
    resolution_m: float,
    inverse_scale: float,
    xy: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Field values (n,) scaled by ``inverse_scale`` and their gradients (n, 2) per metre
    at points (n, 2), bilinear between cell centres of ``values`` (rows, cols) uint8; 0
    and no gradient where the four cells around a point are not all on the grid."""
    n_rows, n_cols = values.shape
    flat = values.reshape(n_rows * n_cols)
    value, gradient = np.empty(xy.shape[0]), np.empty((xy.shape[0], 2))
    for p in range(xy.shape[0]):
        u = (xy[p, 0] - origin_x) / resolution_m - 0.5
        v = (xy[p, 1] - origin_y) / resolution_m - 0.5
        c0, r0 = np.int64(math.floor(u)), np.int64(math.floor(v))
        fu, fv = u - np.float64(c0), v - np.float64(r0)
        gu, gv = 1 - fu, 1 - fv
        inside = c0 >= 0 and r0 >= 0 and c0 + 1 < n_cols and r0 + 1 < n_rows
        corner = r0 * n_cols + c0 if inside else 0  # numpy's path reads cell 0 then
        f00, f01 = np.float64(flat[corner]), np.float64(flat[corner + 1])
        f10, f11 = np.float64(flat[corner + n_cols]), np.float64(flat[corner + n_cols + 1])
        scale = inverse_scale if inside else 0.0
        value[p] = (gv * (gu * f00 + fu * f01) + fv * (gu * f10 + fu * f11)) * scale
        per_m = scale / resolution_m
        gradient[p, 0] = (gv * (f01 - f00) + fv * (f11 - f10)) * per_m
        gradient[p, 1] = (gu * (f10 - f00) + fu * (f11 - f01)) * per_m
    return value, gradient


@numba.njit(nogil=True, cache=True)
def pose_jacobian(
    gradient: np.ndarray, points: np.ndarray, cos_t: float, sin_t: float
) -> np.ndarray:
    """(n, 3): d field / d (x, y, theta) of query points (n, 2) rotated by theta, from the
    field's gradients (n, 2) at the placed points; numpy's operations in its order."""
    jacobian = np.empty((points.shape[0], 3))
    for p in range(points.shape[0]):
        px, py = points[p, 0], points[p, 1]
        jacobian[p, 0], jacobian[p, 1] = gradient[p, 0], gradient[p, 1]
        turn_x = -sin_t * px - cos_t * py
        turn_y = cos_t * px - sin_t * py
        jacobian[p, 2] = gradient[p, 0] * turn_x + gradient[p, 1] * turn_y
    return jacobian
