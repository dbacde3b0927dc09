"""The temporal edge keeps the pose source's step where the match runs to its window's edge."""

from __future__ import annotations

import numpy as np

from core.config import EngineConfig
from core.mapping.local_maps import LocalMap
from core.mapping.nodes import Node
from core.mapping.scan_matching import ScanMatcher
from core.mapping.temporal import on_window_edge, temporal_measurement

REACH_M = 8.0


def corridor_node(node_id: int, start_x: float, door_every_m: float | None) -> Node:
    """A node whose robot drove 1 m along a 2.4 m wide corridor from ``start_x``, seeing
    both walls up to ``REACH_M`` from each of its scans; a 1 m doorway in the left wall
    every ``door_every_m`` (None: featureless walls). Its odometry says it started at 0.9 m
    per node (a 10 % short step): only the walls can tell."""
    x = np.arange(-40.0, 40.0, 0.05)
    door = np.zeros(len(x), dtype=bool)
    if door_every_m is not None:
        door = np.abs((x + door_every_m / 2) % door_every_m - door_every_m / 2) < 0.5
    walls = np.vstack(
        [
            np.column_stack([x[~door], np.full((~door).sum(), 1.2)]),
            np.column_stack([x, np.full(len(x), -1.2)]),
        ]
    )
    scans = np.column_stack([np.linspace(0.0, 1.0, 11), np.zeros(11), np.zeros(11)])
    points = walls - [start_x, 0.0]
    reach = np.sqrt(((points[:, None, :] - scans[None, :, :2]) ** 2).sum(axis=2)).min(axis=1)
    return Node(
        id=node_id,
        t=float(node_id),
        t_due=float(node_id),
        T_odom_node=np.array([0.9 * start_x, 0.0, 0.0]),
        local_map=LocalMap(points[reach <= REACH_M]),
        T_node_scans=scans,
    )


def test_a_featureless_corridor_keeps_the_odometry_step_a_structured_one_the_match() -> None:
    config = EngineConfig()
    matcher = ScanMatcher(config.matcher)
    for doors, matched in ((None, False), (4.0, True)):
        old, new = corridor_node(0, 0.0, doors), corridor_node(1, 1.0, doors)
        edge = temporal_measurement(old, new, matcher, config.matcher, config.odometry)
        window = (config.matcher.temporal_window_m,) * 2 + (config.matcher.temporal_window_rad,)
        result = matcher.match(old.local_map, new.local_map, (0.9, 0.0, 0.0), window)
        assert on_window_edge(result, np.array([0.9, 0.0, 0.0]), window, matcher) is not matched
        if matched:  # the doors fix the step: the match's, near the true 1.0 m
            assert abs(edge.T_i_j[0] - 1.0) < 0.2
        else:  # pulled back to 0.3 m by the overlap: the odometry's 0.9 m instead
            assert result.pose[0] < 0.9 - 0.55
            np.testing.assert_allclose(edge.T_i_j, [0.9, 0.0, 0.0])
