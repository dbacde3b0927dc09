"""wrap_angle on a scalar is the same float as on an array, bit for bit (the hot scalar path
of the grounder's Dijkstra and the matchers must not move any result)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from core.se2 import as_pose, wrap_angle

EDGES = [math.pi, -math.pi, math.nextafter(-math.pi, -4.0), math.nextafter(math.pi, 4.0), 0.0]


@given(st.one_of(st.floats(-1e6, 1e6), st.sampled_from(EDGES), st.integers(-1000, 1000)))
def test_a_scalar_wraps_to_the_arrays_value(theta: float) -> None:
    scalar, array = wrap_angle(theta), wrap_angle(np.array([theta], dtype=np.float64))
    assert type(scalar) is float
    assert scalar == float(array[0]) and math.copysign(1.0, scalar) == np.copysign(1, array[0])
    assert -math.pi <= scalar < math.pi
    assert wrap_angle(np.float64(theta)) == scalar


@given(st.tuples(st.floats(-50, 50), st.floats(-50, 50), st.floats(-1e3, 1e3)))
def test_as_pose_wraps_theta_as_the_array_path_does(pose: tuple[float, float, float]) -> None:
    wrapped = as_pose(pose)
    assert wrapped[:2].tolist() == list(pose[:2])
    assert wrapped[2] == float(wrap_angle(np.array([pose[2]]))[0])
