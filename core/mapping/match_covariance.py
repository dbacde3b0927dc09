"""The covariance of a correlative match (Olson 2009): how sharply the score peaks.

The score is evaluated on a grid of poses around the match's optimum (9 x 9 translations,
7 angles) and weighted by exp((score - best) / temperature); the covariance is those poses'
weighted spread plus the grid's quantization floor. The translations' stride and the
angles' follow ``covariance_half_m`` and ``covariance_half_rad`` of the matcher settings.
The compiled path (``core.mapping.moment_kernels``) gives the numpy path's floats.
"""

from __future__ import annotations

import functools

import numpy as np

from core.config import MatcherSettings
from core.mapping.match_grids import FIELD_SCALE, LikelihoodField, all_field_sums, point_cells
from core.mapping.match_kernels import frozen_view
from core.mapping.moment_kernels import centred_weighted, covariance_surface


def match_covariance(
    field: LikelihoodField,
    points_query: np.ndarray,
    pose: np.ndarray,
    angle_step: float,
    config: MatcherSettings,
) -> np.ndarray:
    """Olson-style moments (3, 3) of exp((score - best) / T) over a grid of poses around
    ``pose`` (x, y, theta) of query points (n, 2) on the reference's ``field``."""
    res = config.resolution_m
    stride_t = max(1, round(config.covariance_half_m / res / 4))
    stride_a = max(1, round(config.covariance_half_rad / angle_step / 3))
    d_theta = stride_a * angle_step * _COVARIANCE_ANGLES
    points = points_query[:: max(1, len(points_query) // config.covariance_points)]
    offsets_rc, samples_xy = _covariance_grid(stride_t, res)
    compiled = config.kernels == "compiled"
    surface = _compiled_surface if compiled else _numpy_surface
    weights, samples = surface(field, points, pose, d_theta, (offsets_rc, samples_xy), config)
    total = weights.sum()
    mean = weights @ samples / total
    if compiled:  # numpy's (k, 3) - (3,) and (k, 3) * (k, 1) go a row of 3 at a time
        centred, weighted = np.empty_like(samples), np.empty_like(samples)
        centred_weighted(samples, mean, weights, (centred, weighted))
    else:
        centred = samples - mean
        weighted = centred * weights[:, None]
    spread = weighted.T @ centred / total
    floor = np.diag([res**2 / 12.0, res**2 / 12.0, angle_step**2 / 12.0])
    return spread + floor


def _numpy_surface(
    field: LikelihoodField,
    points: np.ndarray,
    pose: np.ndarray,
    d_theta: np.ndarray,
    grid: tuple[np.ndarray, np.ndarray],
    config: MatcherSettings,
) -> tuple[np.ndarray, np.ndarray]:
    """The weights (angles * k,) and poses (angles * k, 3) of the covariance's grid
    (offsets (k, 2) in cells, their (x, y) tiled over the angles d_theta), angle-major."""
    offsets_rc, samples_xy = grid
    rows, cols = point_cells(field, points, pose[2] + d_theta, pose[:2])
    sums = all_field_sums(field, rows, cols, offsets_rc, compiled=False)
    scores = sums / (FIELD_SCALE * len(points))
    weights = np.exp((scores - scores.max()) / config.covariance_temperature).ravel()
    samples = np.empty((len(samples_xy), 3))  # (x, y) of the grid, then each pose's angle
    samples[:, :2] = samples_xy
    samples.reshape(len(d_theta), len(offsets_rc), 3)[:, :, 2] = d_theta[:, None]
    return weights, samples


def _compiled_surface(
    field: LikelihoodField,
    points: np.ndarray,
    pose: np.ndarray,
    d_theta: np.ndarray,
    grid: tuple[np.ndarray, np.ndarray],
    config: MatcherSettings,
) -> tuple[np.ndarray, np.ndarray]:
    """``_numpy_surface``'s floats from ``moment_kernels.covariance_surface`` (one call
    for the cells, sums, scores and poses); numpy's cos, sin and exp around it."""
    offsets_rc, samples_xy = grid
    thetas = pose[2] + d_theta
    weights, samples = np.empty(len(samples_xy)), np.empty((len(samples_xy), 3))
    covariance_surface(
        frozen_view(np.ascontiguousarray(field.values)),
        frozen_view(np.ascontiguousarray(points, dtype=np.float64)),
        (np.cos(thetas), np.sin(thetas)),
        (float(pose[0] - field.origin_xy[0]), float(pose[1] - field.origin_xy[1])),
        frozen_view(d_theta),
        float(config.resolution_m),
        offsets_rc,
        (FIELD_SCALE * len(points), float(config.covariance_temperature)),
        (weights, samples),
    )
    np.exp(weights, out=weights)  # the exponents, in place
    return weights, samples


_COVARIANCE_ANGLES = np.arange(-3, 4)


@functools.lru_cache(maxsize=16)
def _covariance_grid(stride_cells: int, resolution_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The covariance's offsets (81, 2) in cells (row, col), their (x, y) in metres tiled
    over its 7 angles (567, 2): the same for every match; shared, never written."""
    cells = stride_cells * np.arange(-4, 5)
    grid_r, grid_c = np.meshgrid(cells, cells, indexing="ij")
    offsets_rc = np.stack([grid_r.ravel(), grid_c.ravel()], axis=1)
    samples_xy = np.column_stack(
        [
            np.tile(offsets_rc[:, 1] * resolution_m, len(_COVARIANCE_ANGLES)),
            np.tile(offsets_rc[:, 0] * resolution_m, len(_COVARIANCE_ANGLES)),
        ]
    )
    offsets_rc.flags.writeable = samples_xy.flags.writeable = False
    return offsets_rc, samples_xy
