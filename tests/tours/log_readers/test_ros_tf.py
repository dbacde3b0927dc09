"""The laser's mount from a chain of tf edges, walked in either direction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.errors import TourFormatError
from core.se2 import compose, inverse
from core.tours.format import Pose2
from core.tours.log_readers.ros_messages import PlanarTransform
from core.tours.log_readers.tf_tree import FrameTree


def edge(parent: str, child: str, x: float, y: float, theta: float) -> PlanarTransform:
    return PlanarTransform(0.0, parent, child, Pose2(x=x, y=y, theta=theta))


def test_a_chain_of_mounts_composes_and_inverts() -> None:
    tree = FrameTree(moving=("odom", "base_link"))
    assert tree.add(edge("odom", "base_link", 5.0, 1.0, 0.3)) is False  # odometry, not a mount
    tree.add(edge("base_link", "plate", 0.2, 0.0, math.pi / 2))
    tree.add(edge("plate", "laser", 0.1, 0.05, 0.1))
    tree.add(edge("laser_optical", "laser", 0.0, 0.0, -0.1))  # a child pointing back up
    expected = compose([0.2, 0.0, math.pi / 2], [0.1, 0.05, 0.1])
    assert np.allclose(tree.lookup("base_link", "laser"), expected)
    assert np.allclose(tree.lookup("laser", "base_link"), inverse(expected))
    assert np.allclose(tree.lookup("base_link", "laser_optical"), compose(expected, [0, 0, 0.1]))
    assert tree.lookup("base_link", "odom") is None


def test_the_first_value_of_an_edge_is_kept() -> None:
    tree = FrameTree()
    assert tree.add(edge("base_link", "laser", 0.3, 0.0, 0.0))
    assert not tree.add(edge("base_link", "laser", 9.0, 9.0, 0.0))
    assert tree.mount("base_link", "laser", "bag").x == 0.3


def test_an_unconnected_laser_names_the_frames_heard() -> None:
    tree = FrameTree()
    tree.add(edge("base_link", "imu", 0.0, 0.0, 0.0))
    with pytest.raises(TourFormatError, match=r"bag: .*'laser'.*frames heard: base_link, imu"):
        tree.mount("base_link", "laser", "bag")
