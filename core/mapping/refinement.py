"""Sub-cell refinement of a correlative match (Hector SLAM's Gauss-Newton on the map).

The correlative search returns the best pose of a grid: translations in whole cells
(5 cm) and angles in whole steps. Its error is then at least the quantization's, about
res / sqrt(12) per axis and match, and a front end chains hundreds of matches. This module
polishes such a pose: the likelihood field is read between cell centres by bilinear
interpolation, and Gauss-Newton minimizes sum (1 - f(T p))^2 over the query points (Kohlbrecher
et al. 2011). The refined pose (the best of the iterations, the grid's own pose included) is kept
only when it stays within the shift the caller allows (``ScanMatcher.refine``: two cells and
two angle steps) of the grid's optimum: a polish of the optimum found, never a jump to
another one.
"""

from __future__ import annotations

import numpy as np

from core.mapping.match_grids import FIELD_SCALE, LikelihoodField
from core.mapping.match_kernels import frozen_view
from core.mapping.refinement_kernels import bilinear, gauss_newton

ITERATIONS = 10
DAMPING = 1e-3  # Levenberg term, of the mean curvature: a corridor's free axis stays put


def interpolated(field: LikelihoodField, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Field values in [0, 1] (n,) and their gradients (n, 2) per metre at points (n, 2),
    bilinear between cell centres; 0 (and no gradient) off the grid. Compiled
    (``refinement_kernels.bilinear``): the floats of ``reference_interpolated``."""
    return bilinear(
        np.ascontiguousarray(field.values),
        float(field.origin_xy[0]),
        float(field.origin_xy[1]),
        float(field.resolution_m),
        1.0 / FIELD_SCALE,
        np.ascontiguousarray(xy, dtype=np.float64),
    )


def reference_interpolated(field: LikelihoodField, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``interpolated`` in numpy (the reference)."""
    res = field.resolution_m
    uv = (xy - field.origin_xy) / res - 0.5  # (column, row) coordinates of cell centres
    corner_cr = np.floor(uv).astype(np.int64)
    c0, r0 = corner_cr[:, 0], corner_cr[:, 1]
    fractions = uv - corner_cr
    fu, fv = fractions[:, 0], fractions[:, 1]
    gu, gv = 1 - fu, 1 - fv
    rows, cols = field.values.shape
    inside = (c0 >= 0) & (r0 >= 0) & (c0 + 1 < cols) & (r0 + 1 < rows)
    corner = np.where(inside, r0 * cols + c0, 0)  # flat index of the cell below-left
    # the four cells around each point: (r0, c0), (r0, c0 + 1), (r0 + 1, c0), (r0 + 1, c0 + 1)
    around = field.values.ravel().take(corner[:, None] + [0, 1, cols, cols + 1]).astype(float)
    f00, f01, f10, f11 = around.T
    value = gv * (gu * f00 + fu * f01) + fv * (gu * f10 + fu * f11)
    d_du = gv * (f01 - f00) + fv * (f11 - f10)
    d_dv = gu * (f10 - f00) + fu * (f11 - f01)
    scale = np.where(inside, 1.0 / FIELD_SCALE, 0.0)
    gradient = np.stack([d_du, d_dv], axis=1) * (scale / res)[:, None]
    return value * scale, gradient


def refine_pose(
    field: LikelihoodField,
    points: np.ndarray,
    pose: np.ndarray,
    max_shift: tuple[float, float],
) -> np.ndarray:
    """The pose (x, y, theta) of query points (n, 2) refined on ``field`` from ``pose``;
    the best-scoring iterate, and ``pose`` itself unless that lies within ``max_shift``
    (metres, radians) of it. The iterations are one compiled call
    (``refinement_kernels.gauss_newton``): ten of them in numpy took about 1 ms a match
    on intel, most of it the overhead of some forty small numpy calls."""
    start = np.asarray(pose, dtype=float)
    points = frozen_view(np.ascontiguousarray(points, dtype=np.float64))
    if len(points) == 0:
        return start
    best = gauss_newton(
        np.ascontiguousarray(field.values),
        (float(field.origin_xy[0]), float(field.origin_xy[1])),
        float(field.resolution_m),
        1.0 / FIELD_SCALE,
        points,
        frozen_view(np.ascontiguousarray(start)),
        ITERATIONS,
        DAMPING,
    )
    offset = best - start
    if np.hypot(offset[0], offset[1]) > max_shift[0] or abs(offset[2]) > max_shift[1]:
        return start
    return best
