"""Pure geometry of the map's glyphs: ellipses, pie wedges, dashes, arrows, rotations.

Everything here is numpy in, numpy out, in metres and radians, so it is tested without a
viser server. Map glyphs lie in the ground plane (x, y) at a given height z.
"""

from __future__ import annotations

import numpy as np

ELLIPSE_SEGMENTS = 40
PIE_ARC_STEP_RAD = np.pi / 24


def yaw_wxyz(theta_rad: float) -> np.ndarray:
    """Quaternion (w, x, y, z) of a rotation by theta about +z."""
    return np.array([np.cos(theta_rad / 2), 0.0, 0.0, np.sin(theta_rad / 2)])


def ellipse_axes(covariance_xy: np.ndarray) -> tuple[float, float, float]:
    """1-sigma ellipse of a 2x2 covariance: (semi-major m, semi-minor m, angle rad).

    The angle is that of the major axis in the covariance's own frame. Negative
    eigenvalues (numerical noise) count as zero.
    """
    values, vectors = np.linalg.eigh(0.5 * (covariance_xy + covariance_xy.T))
    values = np.clip(values, 0.0, None)
    major = vectors[:, 1]
    angle = float(np.arctan2(major[1], major[0]))
    return float(np.sqrt(values[1])), float(np.sqrt(values[0])), angle


def world_covariance_xy(covariance_node: np.ndarray, theta_rad: float) -> np.ndarray:
    """The xy block of a node-frame pose covariance rotated into the world: R Σ Rᵀ."""
    c, s = np.cos(theta_rad), np.sin(theta_rad)
    rotation = np.array([[c, -s], [s, c]])
    return rotation @ np.asarray(covariance_node)[:2, :2] @ rotation.T


def ellipse_segments(
    covariance_xy: np.ndarray, z_m: float = 0.0, segments: int = ELLIPSE_SEGMENTS
) -> np.ndarray:
    """Closed 1-sigma outline around the origin as line segments, shape (segments, 2, 3)."""
    major, minor, angle = ellipse_axes(covariance_xy)
    t = np.linspace(0.0, 2 * np.pi, segments + 1)
    local = np.stack([major * np.cos(t), minor * np.sin(t)], axis=1)
    c, s = np.cos(angle), np.sin(angle)
    xy = local @ np.array([[c, s], [-s, c]])
    points = np.column_stack([xy, np.full(len(xy), z_m)])
    return np.stack([points[:-1], points[1:]], axis=1)


def pie_wedges(
    shares: dict[str, float], radius_m: float, min_share: float = 0.01
) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """One fan mesh (label, vertices (v, 3), faces (f, 3)) per label share, at z = 0.

    Shares are normalized; wedges start at +y and go clockwise in label order, as a pie
    chart is read. Labels below ``min_share`` are left out (they would be invisible).
    """
    total = sum(shares.values())
    if total <= 0:
        return []
    wedges, start = [], np.pi / 2
    for label, share in shares.items():
        sweep = 2 * np.pi * share / total
        if share / total >= min_share:
            wedges.append((label, *_fan(start, start - sweep, radius_m)))
        start -= sweep
    return wedges


def _fan(angle_from: float, angle_to: float, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    steps = max(2, int(np.ceil(abs(angle_to - angle_from) / PIE_ARC_STEP_RAD)) + 1)
    angles = np.linspace(angle_from, angle_to, steps)
    rim = np.column_stack([radius_m * np.cos(angles), radius_m * np.sin(angles), np.zeros(steps)])
    vertices = np.vstack([[0.0, 0.0, 0.0], rim])
    k = np.arange(1, steps)
    faces = np.column_stack([np.zeros(steps - 1, dtype=int), k + 1, k])
    return vertices, faces


def dashed_segments(
    path_xy: np.ndarray, dash_m: float = 0.8, gap_m: float = 0.5, z_m: float = 0.0
) -> np.ndarray:
    """A polyline (m, 2) cut into dashes along its arc length, shape (k, 2, 3)."""
    path_xy = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    if len(path_xy) < 2:
        return np.zeros((0, 2, 3))
    steps = np.linalg.norm(np.diff(path_xy, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(steps)])
    period = dash_m + gap_m
    starts = np.arange(0.0, s[-1], period)
    ends = np.minimum(starts + dash_m, s[-1])
    a = np.column_stack([np.interp(starts, s, path_xy[:, k]) for k in range(2)])
    b = np.column_stack([np.interp(ends, s, path_xy[:, k]) for k in range(2)])
    z = np.full((len(a), 1), z_m)
    return np.stack([np.hstack([a, z]), np.hstack([b, z])], axis=1)


def polyline_segments(points_xy: np.ndarray, z_m: float = 0.0) -> np.ndarray:
    """Consecutive points (m, 2) joined as segments, shape (m-1, 2, 3)."""
    points = np.column_stack(
        [np.asarray(points_xy, dtype=float).reshape(-1, 2), np.full(len(points_xy), z_m)]
    )
    return np.stack([points[:-1], points[1:]], axis=1)


def arrow_mesh(length_m: float) -> tuple[np.ndarray, np.ndarray]:
    """A flat chevron pointing along +x, centred on the origin: vertices (4, 3), faces (2, 3)."""
    half = length_m / 2
    vertices = np.array(
        [
            [half, 0.0, 0.0],
            [-half, 0.6 * half, 0.0],
            [-0.4 * half, 0.0, 0.0],
            [-half, -0.6 * half, 0.0],
        ]
    )
    return vertices, np.array([[0, 1, 2], [0, 2, 3]])
