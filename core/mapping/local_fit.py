"""The front end's local fit: the correlative search's objective climbed from the prediction.

Cartographer's local SLAM refines each scan against its submap by nonlinear least squares
from the motion prediction and runs the correlative (window) search only when configured
to; Hector SLAM has no search at all. Between two scans a tenth of a metre apart the
prediction mostly lies in the optimum's basin: on intel 92 % of the front end's searches
ended within a cell and two angle steps of where Gauss-Newton from the prediction ends.
This module finds that optimum without the search: Gauss-Newton on the bilinear field
(``core.mapping.refinement``) brings the prediction into the basin; its pose, snapped to
the search's grid (anchored at the prediction: translations in cells, angles in the
search's steps), then climbs the search's own objective (the field sum plus the heading
prior's log, ``scan_matching``'s units) over its grid neighbours until none is better: a
local optimum of exactly what the search maximizes, which is the search's pose whenever
the global optimum is the one in the prediction's basin. A neighbour moves the points by
about a cell: one cell in x or y, and in angle as many steps as turn a point at the points'
mean range by a cell (a step turns the farthest one by a cell). With neighbours one angle
step away the climb stopped short of the search's heading on 5 of the 78 fits of the
intel prefix of the tests, 2-4 steps towards the prediction, and the prefix's heading drift
grew from 2.5 to 3.4 degrees; with these, no fit there differs from the search.

The climb (``climb_kernels``) keeps only a strict local optimum (on a plateau the search's
tie rule picks among equals) that no heading of the window beats: the headings every
neighbourhood's width across it, at its translation and the 8 around it. Without that
check a fit stopped short of a heading slip (on MIT CSAIL, whose odometry loses up to a
third of a turn, 33 of 1,712 kept fits were not the search's optimum, most 5-35 steps
of heading nearer the prediction; with it 8 of 1,701, at most 0.011 of score below it).
The caller (``front_end``) keeps the fit only when its score passes the front end's own
acceptance, it lies inside the window (not on its edge, which asks for a wider search) and
the covariance surface around it (``match_covariance``: 9 x 9 translations two cells apart
at 7 angles, computed for the match anyway) has no pose scoring more; otherwise the
window's branch and bound runs.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from core.config import MatcherSettings
from core.mapping.climb_kernels import climb_grid
from core.mapping.match_grids import FIELD_SCALE, LikelihoodField, likelihood_field
from core.mapping.match_kernels import frozen_view
from core.mapping.refinement import DAMPING, ITERATIONS
from core.mapping.refinement_kernels import gauss_newton
from core.se2 import wrap_angle

_NEIGHBOURS_RC = np.array([(r, c) for r in (-1, 0, 1) for c in (-1, 0, 1)], dtype=np.int64)
_NEIGHBOURS_RC.flags.writeable = False
CLIMB_STEPS = 32  # grid moves at most (a basin is a few cells wide; the window 13 x 13)


def climb(
    field: LikelihoodField,
    points: np.ndarray,
    prior: np.ndarray,
    half_cells: tuple[int, int, int],
    angle_step: float,
    heading_prior: tuple[float, float] | None,
) -> tuple[np.ndarray, float, int] | None:
    """A local optimum (pose, score) of the search's objective near ``prior`` (x, y, theta)
    for query points (n, 2): Gauss-Newton from the prior, then a climb on the search grid of
    half sizes ``half_cells`` (rows, cols, angles) and step ``angle_step`` around it. The
    objective is the field sum minus ``heading_prior``'s (temperature, sigma_rad) penalty as
    ``scan_matching._heading_penalty`` computes it; with the poses scored. None when the
    climb leaves the window (the optimum may lie on or past its edge), does not settle, or
    stops where a neighbour scores as much (the search's tie rule picks among equals)."""
    if len(points) == 0:
        return None
    res = float(field.resolution_m)
    start = np.asarray(prior, dtype=float)
    refined = gauss_newton(
        np.ascontiguousarray(field.values),
        (float(field.origin_xy[0]), float(field.origin_xy[1])),
        res,
        1.0 / FIELD_SCALE,
        frozen_view(np.ascontiguousarray(points, dtype=np.float64)),
        frozen_view(start.copy()),
        ITERATIONS,
        DAMPING,
    )
    if not np.all(np.isfinite(refined)):
        return None
    at = np.array(
        [
            round((refined[1] - start[1]) / res),
            round((refined[0] - start[0]) / res),
            round(wrap_angle(refined[2] - start[2]) / angle_step),
        ],
        dtype=np.int64,
    )
    limits = np.array(half_cells, dtype=np.int64)
    # a neighbour moves the points a cell: one cell in x or y, or the angle that turns a
    # point at the points' mean range by a cell (the step turns the farthest one a cell)
    reach = np.hypot(points[:, 0], points[:, 1])
    spread = max(1, round(float(reach.max()) / max(float(reach.mean()), res)))
    k = np.arange(-(limits[2] + spread), limits[2] + spread + 1)  # every angle it may read
    thetas = start[2] + k * angle_step
    tables = (np.cos(thetas), np.sin(thetas), _penalty(k * angle_step, len(points), heading_prior))
    grid = (float(start[0]), float(start[1]), float(field.origin_xy[0]))
    moves, best_sum = climb_grid(
        np.ascontiguousarray(field.values),
        frozen_view(np.ascontiguousarray(points, dtype=np.float64)),
        (*grid, float(field.origin_xy[1]), res),
        tables,
        at,
        limits,
        _NEIGHBOURS_RC,
        spread,
        CLIMB_STEPS,
    )
    if moves < 0:
        return None  # on or past the window's edge, still rising, or on a plateau: the search
    theta = wrap_angle(float(thetas[at[2] + len(k) // 2]))
    pose = np.array([start[0] + at[1] * res, start[1] + at[0] * res, theta])
    score = float(best_sum / (FIELD_SCALE * len(points)))
    return pose, score, (moves + 1) * (2 * spread + 1) * len(_NEIGHBOURS_RC)


def _penalty(d_theta: np.ndarray, n_points: int, prior: tuple[float, float] | None) -> np.ndarray:
    """``scan_matching._heading_penalty`` for angles ``d_theta`` off the prior's heading."""
    if prior is None:
        return np.zeros(len(d_theta), dtype=np.int64)
    temperature, sigma = prior
    per_score = temperature * (d_theta / sigma) ** 2 / 2.0
    return np.round(per_score * FIELD_SCALE * n_points).astype(np.int64)


def angle_cells(half_rad: float, step_rad: float) -> int:
    """The search's angle half count (``scan_matching._angles``): k * step for |k| <= n."""
    return min(int(half_rad / step_rad + 1e-9), int(math.pi / step_rad))


def angular_step(config: MatcherSettings, max_range_m: float) -> float:
    """The search's angle step: the configured one, else the angle over which the query's
    farthest point moves one cell (no finer than ``min_angular_step_rad``)."""
    return config.angular_step_rad or max(
        config.min_angular_step_rad, math.atan(config.resolution_m / max_range_m)
    )


@functools.cache
def warm_climb() -> None:
    """Load (or compile) the climb's kernels before the first scan, with the argument types
    the front end passes: one climb on an L of walls (whatever the matcher's kernels, the
    fit's are compiled)."""
    walls = np.array(
        [[x, 1.0] for x in np.arange(-1.0, 1.0, 0.05)] + [[1.0, 0.05 * k] for k in range(20)]
    )
    field = likelihood_field(walls, 0.05, 0.05)
    climb(field, walls[::2], np.array([0.02, -0.01, 0.01]), (6, 6, 30), 0.005, (0.02, 0.15))
