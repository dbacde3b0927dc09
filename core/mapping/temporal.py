"""The temporal edge: the step from the previous node, refined by matching local maps.

Two successive local maps overlap most when they coincide, and a correlative score rewards
overlap: each map is dense near its own node and stops at the laser's reach, so the query's
points past the reference's reach or where its walls thin out score more when the new map
is pulled back into the old one. Where the walls fix the step (doors, corners, rooms) that
pull is small against them; along a featureless corridor nothing opposes it and the
optimum runs to the search window's edge, a step shorter than the robot's by the whole
window. On the held-out tour (a 61 m hall), the temporal matches' steps along the motion
were 0.147 m short on average, dozens of 2.16 m steps matched as 1.43-1.50 m (the front
end's step minus the 0.6 m window), while the front end's were 0.009 m short: the map came
out about 11 % short. Such a match is no measurement; the step keeps the pose source's.
"""

from __future__ import annotations

import numpy as np

from core.config import MatcherSettings, OdometryModel
from core.mapping.covariances import odometry_covariance, to_tangent
from core.mapping.nodes import Node
from core.mapping.pose_graph import Constraint
from core.mapping.scan_matching import MatchResult, ScanMatcher
from core.se2 import between


def on_window_edge(
    result: MatchResult,
    prior: np.ndarray,
    window: tuple[float, float, float],
    matcher: ScanMatcher,
) -> bool:
    """Whether the grid optimum is a translation at the discretized window's outermost
    cells (x or y): the search stopped there, not the score."""
    resolution = matcher.config.resolution_m
    half = np.array([int(w / resolution + 1e-9) * resolution for w in window[:2]])
    offset = np.abs(np.asarray(result.pose[:2], dtype=float) - np.asarray(prior[:2]))
    return bool(np.any(offset >= half - 1e-6))


def temporal_measurement(
    previous: Node,
    node: Node,
    matcher: ScanMatcher,
    settings: MatcherSettings,
    odometry: OdometryModel,
) -> Constraint:
    """The edge to the previous node: the pose source's step (odometry, or the front end's
    corrected trajectory), refined by matching the two local maps when they match (on
    ACES, the front end's chained covariance alone gave 0.30 m relation error, 0.049 m
    with the match). A match whose optimum lies on the search window's edge keeps the pose
    source's step: the score still rises past the edge, so the match found no optimum (see
    ``on_window_edge``).

    Computed once per node and shared by every particle (it depends only on the two
    local maps and the step between them).
    """
    T_odom = between(previous.T_odom_node, node.T_odom_node)
    odometry_cov = (
        odometry_covariance(T_odom, odometry)
        if node.step_covariance is None
        else node.step_covariance
    )
    window = (settings.temporal_window_m, settings.temporal_window_m, settings.temporal_window_rad)
    if not matcher.can_match(previous.local_map, node.local_map):
        return Constraint(previous.id, node.id, T_odom, odometry_cov)
    maps = (previous.local_map, node.local_map)
    result = matcher.match(*maps, T_odom, window, with_covariance=False)  # for a kept match
    if result.score < settings.min_temporal_score or on_window_edge(
        result, T_odom, window, matcher
    ):
        return Constraint(previous.id, node.id, T_odom, odometry_cov)
    result = matcher.refine(*maps, matcher.with_covariance(*maps, result))
    pose = np.asarray(result.pose, dtype=float)
    floor = np.diag([odometry.floor_var, odometry.floor_var, odometry.floor_var / 10])
    return Constraint(
        previous.id, node.id, pose, to_tangent(result.covariance, float(pose[2])) + floor
    )
