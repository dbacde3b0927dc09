"""between and compose of two float64 pose arrays take one compiled call
(``core.se2_poses``); its floats are the Python path's (what any other sequence takes), bit
for bit, and a non-finite pose still raises."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from core.se2 import between, compose, wrap_angle
from core.se2_poses import wrap

EDGES = [math.pi, -math.pi, math.nextafter(-math.pi, -4.0), math.nextafter(math.pi, 4.0), 0.0]
ANGLE = st.one_of(
    st.floats(-1e3, 1e3), st.sampled_from(EDGES), st.sampled_from([-0.0, 3 * math.pi])
)
POSE = st.tuples(st.floats(-1e4, 1e4), st.floats(-1e4, 1e4), ANGLE)


def _bits(values: np.ndarray) -> list[tuple[float, float]]:
    return [(v, math.copysign(1.0, v)) for v in values.tolist()]


@given(POSE, POSE)
def test_the_compiled_call_gives_the_python_paths_floats(
    a: tuple[float, float, float], b: tuple[float, float, float]
) -> None:
    for operation in (between, compose):
        compiled = operation(np.array(a), np.array(b))
        python = operation(list(a), list(b))  # not an array: the Python path
        assert _bits(compiled) == _bits(python)
        assert -math.pi <= compiled[2] < math.pi


@given(ANGLE)
def test_the_compiled_wrap_is_se2s(theta: float) -> None:
    ours, theirs = wrap(theta), wrap_angle(theta)
    assert ours == theirs and math.copysign(1.0, ours) == math.copysign(1.0, theirs)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_pose_still_raises(bad: float) -> None:
    for operation in (between, compose):
        with pytest.raises(ValueError, match="finite"):
            operation(np.array([0.0, bad, 0.0]), np.zeros(3))
        with pytest.raises(ValueError, match="finite"):
            operation(np.zeros(3), np.array([0.0, 0.0, bad]))
