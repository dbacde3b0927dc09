"""The covariance of a correlative match (Olson 2009): how sharply the score peaks.

The score is evaluated on a grid of poses around the match's optimum (9 x 9 translations,
7 angles) and weighted by exp((score - best) / temperature); the covariance is those poses'
weighted spread plus the grid's quantization floor. The translations' stride and the
angles' follow ``covariance_half_m`` and ``covariance_half_rad`` of the matcher settings.
"""

from __future__ import annotations

import functools

import numpy as np

from core.config import MatcherSettings
from core.mapping.match_grids import FIELD_SCALE, LikelihoodField, all_field_sums, point_cells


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
    compiled = config.kernels == "compiled"
    rows, cols = point_cells(field, points, pose[2] + d_theta, pose[:2], compiled)
    offsets_rc, samples_xy = _covariance_grid(stride_t, res)
    scores = all_field_sums(field, rows, cols, offsets_rc, compiled) / (FIELD_SCALE * len(points))
    weights = np.exp((scores - scores.max()) / config.covariance_temperature).ravel()
    samples = np.empty((len(samples_xy), 3))  # (x, y) of the grid, then each pose's angle
    samples[:, :2] = samples_xy
    samples.reshape(len(d_theta), len(offsets_rc), 3)[:, :, 2] = d_theta[:, None]
    total = weights.sum()
    mean = weights @ samples / total
    centred = samples - mean
    spread = (centred * weights[:, None]).T @ centred / total
    floor = np.diag([res**2 / 12.0, res**2 / 12.0, angle_step**2 / 12.0])
    return spread + floor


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
