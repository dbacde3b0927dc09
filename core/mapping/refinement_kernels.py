"""The sub-cell refinement's per-point work compiled (numba, cached to disk).

``refinement.refine_pose`` reads the likelihood field between cell centres at every
Gauss-Newton iteration. ``bilinear`` does that read in one pass with the float operations
of ``refinement.reference_interpolated`` in its order (a test checks them bit for bit);
``gauss_newton`` runs the whole loop (placing, reading, the normal equations, the 3 x 3
solve) in one call, where numpy took some forty small calls per iteration.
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
def gauss_newton(
    values: np.ndarray,
    origin_xy: tuple[float, float],
    resolution_m: float,
    inverse_scale: float,
    points: np.ndarray,
    start: np.ndarray,
    iterations: int,
    damping: float,
) -> np.ndarray:
    """``refinement.refine_pose``'s iterations from ``start`` (3,) for points (n, 2), n > 0,
    on the field ``values``: the best-scoring iterate (3,), the last one included. Each
    iteration places the points, reads the field (``bilinear``), and solves the damped
    normal equations (3 x 3, Gaussian elimination with partial pivoting); a non-finite
    step ends the iterations. The sums run point by point (numpy's mean is pairwise and
    its products are BLAS's), so a pose agrees with the numpy loop's to rounding."""
    n = points.shape[0]
    xy = np.empty((n, 2))
    current, best, best_value = start.copy(), start.copy(), -1.0
    for _ in range(iterations):
        mean, value, gradient = _read(
            values, origin_xy, resolution_m, inverse_scale, points, current, xy
        )
        if mean > best_value:
            best, best_value = current.copy(), mean
        c, s = math.cos(current[2]), math.sin(current[2])
        normal, rhs = np.zeros((3, 3)), np.zeros(3)
        for p in range(n):
            px, py = points[p, 0], points[p, 1]
            j = (
                gradient[p, 0],
                gradient[p, 1],
                gradient[p, 0] * (-s * px - c * py) + gradient[p, 1] * (c * px - s * py),
            )
            residual = 1.0 - value[p]
            for a in range(3):
                rhs[a] += j[a] * residual
                for b in range(a, 3):
                    normal[a, b] += j[a] * j[b]
        for a in range(3):
            for b in range(a):
                normal[a, b] = normal[b, a]
        extra = damping * (normal[0, 0] + normal[1, 1] + normal[2, 2]) / 3 + 1e-12
        for a in range(3):
            normal[a, a] += extra
        step = _solve3(normal, rhs)
        if not (np.isfinite(step[0]) and np.isfinite(step[1]) and np.isfinite(step[2])):
            break
        current = current + step
    mean = _read(values, origin_xy, resolution_m, inverse_scale, points, current, xy)[0]
    return current if mean > best_value else best


@numba.njit(nogil=True, cache=True)
def _read(
    values: np.ndarray,
    origin_xy: tuple[float, float],
    resolution_m: float,
    inverse_scale: float,
    points: np.ndarray,
    pose: np.ndarray,
    xy: np.ndarray,
) -> tuple[float, np.ndarray, np.ndarray]:
    """(mean value, values (n,), gradients (n, 2)) of points (n, 2) placed at pose, into
    ``xy`` (n, 2)."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    for p in range(points.shape[0]):
        px, py = points[p, 0], points[p, 1]
        xy[p, 0] = px * c - py * s + pose[0]
        xy[p, 1] = px * s + py * c + pose[1]
    value, gradient = bilinear(values, origin_xy[0], origin_xy[1], resolution_m, inverse_scale, xy)
    total = 0.0
    for p in range(value.shape[0]):
        total += value[p]
    return total / value.shape[0], value, gradient


@numba.njit(nogil=True, cache=True)
def _solve3(matrix: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """x with matrix (3, 3) x = rhs (3,), by elimination with partial pivoting (as LAPACK's
    dgesv); a zero pivot gives non-finite entries."""
    m, x = matrix.copy(), rhs.copy()
    for k in range(3):
        pivot = k
        for i in range(k + 1, 3):
            if abs(m[i, k]) > abs(m[pivot, k]):
                pivot = i
        if pivot != k:
            for j in range(3):
                m[k, j], m[pivot, j] = m[pivot, j], m[k, j]
            x[k], x[pivot] = x[pivot], x[k]
        if m[k, k] == 0.0:
            return np.full(3, np.nan)
        for i in range(k + 1, 3):
            factor = m[i, k] / m[k, k]
            for j in range(k, 3):
                m[i, j] -= factor * m[k, j]
            x[i] -= factor * x[k]
    for k in range(2, -1, -1):
        for j in range(k + 1, 3):
            x[k] -= m[k, j] * x[j]
        x[k] /= m[k, k]
    return x
