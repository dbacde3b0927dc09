"""compose, inverse and between on Python floats (``core.se2_kernels``) are the numpy
expressions they replace, bit for bit: each rotated coordinate is one correctly rounded fused
multiply-add (checked against exact rational arithmetic), which is what this machine's
OpenBLAS gemv computes for ``rotation(theta) @ xy`` (where it fuses: kernels differ by
CPU); signed zeros included."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from core.se2 import as_pose, between, compose, inverse, rotation, transform_points, wrap_angle

ZEROS_AND_EDGES = [0.0, -0.0, math.pi, -math.pi, math.nextafter(-math.pi, -4.0), 1e-300]
value = st.one_of(
    st.floats(-1e4, 1e4),
    st.floats(-1e-6, 1e-6),
    st.sampled_from(ZEROS_AND_EDGES),
)
poses = st.tuples(value, value, st.one_of(st.floats(-20.0, 20.0), st.sampled_from(ZEROS_AND_EDGES)))


def fused(a: float, b: float, c: float) -> float:
    """a * b + c rounded once; a zero result takes IEEE's sign of a * b + c."""
    exact = Fraction(a) * Fraction(b) + Fraction(c)
    if exact != 0:
        return float(exact)
    product_negative = (math.copysign(1.0, a) * math.copysign(1.0, b)) < 0
    return -0.0 if product_negative and math.copysign(1.0, c) < 0 else 0.0


def same(actual: np.ndarray, expected: list[float]) -> bool:
    return np.asarray(actual).tobytes() == np.array(expected, dtype=np.float64).tobytes()


@given(poses, poses)
def test_compose_rounds_each_rotated_coordinate_once(a: tuple, b: tuple) -> None:
    ax, ay, at = as_pose(a).tolist()
    bx, by, bt = as_pose(b).tolist()
    c, s = math.cos(at), math.sin(at)
    x = ax + fused(c, bx, (-s) * by + 0.0)
    y = ay + fused(s, bx, c * by + 0.0)
    assert same(compose(a, b), [x, y, wrap_angle(at + bt)])


@given(poses, poses)
def test_inverse_and_between_round_each_coordinate_once(a: tuple, b: tuple) -> None:
    x, y, theta = as_pose(a).tolist()
    c, s = math.cos(theta), math.sin(theta)
    expected = [-fused(s, y, c * x + 0.0), -fused(c, y, (-s) * x + 0.0), wrap_angle(-theta)]
    assert same(inverse(a), expected)
    assert same(between(a, b), compose(inverse(a), b).tolist())


def _blas_fuses(transposed: bool) -> bool:
    """Whether numpy's 2x2 gemv (``rotation.T @ xy`` when ``transposed``) fuses here, in a
    case where fused and plain sums differ: OpenBLAS's kernels differ by CPU (on an AMD
    EPYC the plain gemv fuses and the transposed one does not)."""
    theta, xy = 0.1, np.array([1.0 / 3.0, 2.0 / 7.0])
    c, s = math.cos(theta), math.sin(theta)
    if transposed:
        got = float((rotation(theta).T @ xy)[0])
        return got == fused(c, xy[0], s * xy[1]) != c * xy[0] + s * xy[1]
    got = float((rotation(theta) @ xy)[0])
    return got == fused(c, xy[0], (-s) * xy[1]) != c * xy[0] - s * xy[1]


@pytest.mark.skipif(not _blas_fuses(False), reason="this machine's BLAS does not fuse the gemv")
@given(poses, poses)
def test_compose_is_the_numpy_expression_where_blas_fuses(a: tuple, b: tuple) -> None:
    a_b, b_c = as_pose(a), as_pose(b)
    xy = a_b[:2] + rotation(a_b[2]) @ b_c[:2]
    assert same(compose(a, b), [xy[0], xy[1], wrap_angle(a_b[2] + b_c[2])])


@pytest.mark.skipif(not _blas_fuses(True), reason="this machine's BLAS does not fuse gemv_t")
@given(poses)
def test_inverse_is_the_numpy_expression_where_blas_fuses(a: tuple) -> None:
    a_b = as_pose(a)
    back = -(rotation(a_b[2]).T @ a_b[:2])
    assert same(inverse(a), [back[0], back[1], wrap_angle(-a_b[2])])


def test_a_pose_of_any_sequence_or_dtype_reads_as_the_float64_array() -> None:
    reference = np.array([1.5, -2.0, 4.0])
    for pose in ([1.5, -2, 4], (1.5, -2.0, 4.0), reference.astype(np.float32), reference[None]):
        assert same(compose(pose, reference), compose(reference, reference).tolist())
    for bad in ([1.0, 2.0], [math.nan, 0.0, 0.0], [0.0, math.inf, 0.0], np.zeros((2, 3))):
        with pytest.raises(ValueError):
            between(bad, reference)


points_rows = st.lists(st.tuples(value, value), min_size=0, max_size=40)


def _numpy_transform(points: np.ndarray, pose: tuple) -> np.ndarray:
    """``transform_points``'s numpy expression, which the compiled pass replaces."""
    x, y, theta = as_pose(pose).tolist()
    return points @ rotation(theta).T + np.array([x, y])


@given(points_rows, poses)
def test_transform_points_rounds_each_coordinate_as_fused_then_translated(
    rows: list, pose: tuple
) -> None:
    points = np.array(rows, dtype=np.float64).reshape(-1, 2)
    x, y, theta = as_pose(pose).tolist()
    c, s = math.cos(theta), math.sin(theta)
    one = len(rows) == 1  # a single row is numpy's gemv, more rows its gemm
    expected = [
        [
            (fused(p0, c, p1 * -s + 0.0) if one else fused(p1, -s, p0 * c + 0.0)) + x,
            (fused(p0, s, p1 * c + 0.0) if one else fused(p1, c, p0 * s + 0.0)) + y,
        ]
        for p0, p1 in points.tolist()
    ]
    assert same(transform_points(points, pose), expected or np.zeros((0, 2)).tolist())


def _transform_fuses() -> bool:
    """Whether numpy's ``points @ rotation.T`` rounds here as the compiled pass does, for
    several rows (gemm) and for one (gemv), on rows where fused and plain sums differ."""
    theta = 0.1
    c, s = math.cos(theta), math.sin(theta)
    rows = np.random.default_rng(0).normal(size=(64, 2)).tolist()
    many = (np.array(rows) @ rotation(theta).T)[:, 0].tolist()
    one = [float((np.array([row]) @ rotation(theta).T)[0, 0]) for row in rows]
    gemm = [fused(p1, -s, p0 * c + 0.0) for p0, p1 in rows]
    gemv = [fused(p0, c, p1 * -s + 0.0) for p0, p1 in rows]
    plain = [p0 * c + p1 * -s for p0, p1 in rows]
    return many == gemm != plain and one == gemv != plain


NOT_FUSED = "this machine's BLAS rounds points @ rotation.T otherwise"


@pytest.mark.skipif(not _transform_fuses(), reason=NOT_FUSED)
@given(points_rows, poses)
def test_transform_points_gives_the_numpy_expressions_floats(rows: list, pose: tuple) -> None:
    points = np.array(rows, dtype=np.float64).reshape(-1, 2)
    moved = transform_points(points, pose)
    assert moved.shape == points.shape
    assert moved.tobytes() == _numpy_transform(points, pose).tobytes()


@pytest.mark.skipif(not _transform_fuses(), reason=NOT_FUSED)
def test_transform_points_of_any_layout_or_dtype_is_the_numpy_expressions() -> None:
    rng = np.random.default_rng(3)
    pose = (0.5, -1.25, 2.0)
    wide = rng.normal(size=(300, 4)) * 30.0
    frozen = wide[:, :2].copy()
    frozen.flags.writeable = False  # the node builder's frozen views
    for points in (wide[:, 1:3], wide[::3, :2], frozen, frozen.astype(np.float32), wide[:1, :2]):
        expected = _numpy_transform(np.asarray(points, dtype=np.float64).reshape(-1, 2), pose)
        assert transform_points(points, pose).tobytes() == expected.tobytes()
    assert transform_points([1.0, 2.0], pose).shape == (1, 2)
