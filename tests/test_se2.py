"""SE2 helpers: group laws on random poses, wrapping, point transforms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from core.se2 import as_pose, between, compose, inverse, transform_points, wrap_angle

coordinate = st.floats(-50.0, 50.0)
angle = st.floats(-10.0, 10.0)
poses = st.tuples(coordinate, coordinate, angle).map(np.array)


def assert_pose_close(actual: np.ndarray, expected: np.ndarray) -> None:
    assert actual[:2] == pytest.approx(expected[:2], abs=1e-9)
    assert abs(wrap_angle(actual[2] - expected[2])) < 1e-9


@given(poses)
def test_inverse_composes_to_identity(T_a_b: np.ndarray) -> None:
    assert_pose_close(compose(T_a_b, inverse(T_a_b)), np.zeros(3))
    assert_pose_close(compose(inverse(T_a_b), T_a_b), np.zeros(3))


@given(poses, poses, poses)
def test_compose_is_associative(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> None:
    assert_pose_close(compose(compose(p, q), r), compose(p, compose(q, r)))


@given(poses, poses)
def test_between_undoes_compose(T_w_a: np.ndarray, T_a_b: np.ndarray) -> None:
    assert_pose_close(between(T_w_a, compose(T_w_a, T_a_b)), T_a_b)


@given(poses, st.lists(st.tuples(coordinate, coordinate), min_size=1, max_size=5))
def test_transform_points_agrees_with_compose(T_a_b: np.ndarray, points: list) -> None:
    points_b = np.array(points)
    points_a = transform_points(points_b, T_a_b)
    for point_b, point_a in zip(points_b, points_a):
        through_pose = compose(T_a_b, [point_b[0], point_b[1], 0.0])[:2]
        assert point_a == pytest.approx(through_pose, abs=1e-9)


@given(st.floats(-100.0, 100.0))
def test_wrap_angle_range_and_equivalence(theta: float) -> None:
    wrapped = wrap_angle(theta)
    assert -math.pi <= wrapped < math.pi
    assert math.cos(wrapped) == pytest.approx(math.cos(theta), abs=1e-9)
    assert math.sin(wrapped) == pytest.approx(math.sin(theta), abs=1e-9)


def test_quarter_turn_moves_x_axis_to_y_axis() -> None:
    assert transform_points([[1.0, 0.0]], (1.0, 2.0, math.pi / 2))[0] == pytest.approx([1, 3])


def test_as_pose_rejects_wrong_shape_and_nan() -> None:
    with pytest.raises(ValueError):
        as_pose([1.0, 2.0])
    with pytest.raises(ValueError):
        as_pose([1.0, float("nan"), 0.0])


def test_wrap_angle_edges_of_the_half_open_range() -> None:
    below_minus_pi = np.nextafter(-math.pi, -math.inf)
    assert wrap_angle(-math.pi) == -math.pi
    assert wrap_angle(math.pi) == -math.pi
    assert wrap_angle(below_minus_pi) == -math.pi  # the plain modulo formula gives +pi here
    assert wrap_angle(3 * math.pi) == pytest.approx(-math.pi)
    assert wrap_angle(-2 * math.pi) == 0.0
    assert isinstance(wrap_angle(1.0), float)


def test_wrap_angle_of_an_array_matches_the_scalar_wrap() -> None:
    rng = np.random.default_rng(0)
    angles = np.concatenate(
        [rng.uniform(-20.0, 20.0, 983), rng.uniform(-1e6, 1e6, 100), np.arange(-8, 9) * np.pi]
    ).reshape(100, 11)
    wrapped = wrap_angle(angles)
    assert wrapped.shape == angles.shape
    assert np.all((wrapped >= -math.pi) & (wrapped < math.pi))
    assert [wrap_angle(float(a)) for a in angles.ravel()] == wrapped.ravel().tolist()
    # away from the -pi edge it is the plain modulo formula, bit for bit
    plain = (angles + np.pi) % (2 * np.pi) - np.pi
    assert np.array_equal(wrapped[plain < math.pi], plain[plain < math.pi])
