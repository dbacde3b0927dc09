import numpy as np
import pytest

from frontend.geometry import (
    dashed_segments,
    ellipse_axes,
    ellipse_segments,
    pie_wedges,
    polyline_segments,
    world_covariance_xy,
    yaw_wxyz,
)


def _rotated(sigma_major: float, sigma_minor: float, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    rotation = np.array([[c, -s], [s, c]])
    return rotation @ np.diag([sigma_major**2, sigma_minor**2]) @ rotation.T


def test_ellipse_axes_are_the_one_sigma_eigen_decomposition():
    major, minor, angle = ellipse_axes(_rotated(2.0, 0.5, np.radians(30)))
    assert major == pytest.approx(2.0)
    assert minor == pytest.approx(0.5)
    # An axis has no direction: 30 degrees or 210 degrees are the same ellipse.
    assert np.tan(angle) == pytest.approx(np.tan(np.radians(30)))


def test_ellipse_outline_lies_at_mahalanobis_distance_one():
    covariance = _rotated(1.5, 0.3, 1.1)
    segments = ellipse_segments(covariance, z_m=0.05, segments=40)
    assert segments.shape == (40, 2, 3)
    points = segments[:, 0, :2]
    d2 = np.einsum("ij,jk,ik->i", points, np.linalg.inv(covariance), points)
    assert np.allclose(d2, 1.0)
    assert np.allclose(segments[:, :, 2], 0.05)
    assert np.allclose(segments[1:, 0], segments[:-1, 1])  # a closed chain
    assert np.allclose(segments[0, 0], segments[-1, 1])


def test_node_frame_covariance_turns_with_the_heading():
    node = np.diag([4.0, 1.0, 0.1])  # long along the node's x axis
    world = world_covariance_xy(node, np.pi / 2)
    assert np.allclose(world, np.diag([1.0, 4.0]))  # facing +y: long along world y


def test_negative_eigenvalues_count_as_zero():
    assert ellipse_axes(np.array([[1.0, 0.0], [0.0, -1e-12]]))[1] == 0.0


def test_pie_wedges_share_the_circle_in_proportion():
    wedges = pie_wedges({"gym": 0.6, "hallway": 0.3, "lab": 0.1}, radius_m=1.0)
    assert [label for label, _, _ in wedges] == ["gym", "hallway", "lab"]
    areas = []
    for _, vertices, faces in wedges:
        a, b, c = (vertices[faces[:, k], :2] for k in range(3))
        u, v = b - a, c - a
        areas.append(0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]).sum())
        assert np.allclose(np.linalg.norm(vertices[1:, :2], axis=1), 1.0)
    assert np.array(areas) / sum(areas) == pytest.approx([0.6, 0.3, 0.1], abs=0.01)


def test_pie_wedges_drop_invisible_shares_and_empty_pies():
    assert [w[0] for w in pie_wedges({"a": 0.995, "b": 0.005}, 1.0)] == ["a"]
    assert pie_wedges({"a": 0.0}, 1.0) == []


def test_dashes_cover_the_path_with_gaps():
    path = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 3.0]])  # 13 m
    dashes = dashed_segments(path, dash_m=1.0, gap_m=1.0)
    lengths = np.linalg.norm(dashes[:, 1] - dashes[:, 0], axis=1)
    assert len(dashes) == 7
    assert lengths.sum() == pytest.approx(7.0, abs=0.3)  # a corner dash is cut short
    assert dashed_segments(np.zeros((1, 2))).shape == (0, 2, 3)


def test_polyline_and_yaw():
    assert polyline_segments(np.array([[0, 0], [1, 0], [1, 1]])).shape == (2, 2, 3)
    assert np.allclose(yaw_wxyz(np.pi), [0.0, 0.0, 0.0, 1.0], atol=1e-12)
