"""``core.se2``'s between and compose of two whole poses in one compiled call (numba).

The Python path reads each pose's three floats, checks them, wraps both angles and runs
the rotation kernels of ``core.se2_kernels``: five Python calls and four wraps per between,
which the engine, the verifier and the evaluation make tens of thousands of times a tour.
These kernels do the same float64 operations in the same order (``se2.wrap_angle``'s
scalar wrap is Python's float modulo, which numba's ``%`` reproduces: the remainder takes
the divisor's sign), so the results are the Python path's, bit for bit. A pose with a
non-finite number reports failure, and ``core.se2`` then takes the Python path (which
raises as before). Compiled when this module is imported (explicit signatures, cached).
"""

from __future__ import annotations

import math

import numba

from core.se2_kernels import compose_xy, inverse_xy

_TWO_PI = 2.0 * math.pi
_POSE = "Tuple((float64, float64, float64, boolean))"
_SIX = "(float64, float64, float64, float64, float64, float64)"


@numba.njit("float64(float64)", cache=True, nogil=True)
def wrap(theta: float) -> float:
    """``se2.wrap_angle`` of a float: to [-pi, pi), the same operations."""
    scalar = (theta + math.pi) % _TWO_PI - math.pi
    return scalar - _TWO_PI if scalar >= math.pi else scalar


@numba.njit("boolean" + _SIX, cache=True, nogil=True)
def _finite(ax: float, ay: float, a_theta: float, bx: float, by: float, b_theta: float) -> bool:
    """Whether the two poses' six numbers are all finite."""
    finite = True
    for v in (ax, ay, a_theta, bx, by, b_theta):
        finite = finite and math.isfinite(v)
    return finite


@numba.njit(_POSE + _SIX, cache=True, nogil=True)
def between_pose(
    ax: float, ay: float, a_raw: float, bx: float, by: float, b_raw: float
) -> tuple[float, float, float, bool]:
    """``se2.between(a, b)`` as (x, y, theta, finite): a and b as read, angles unwrapped."""
    if not _finite(ax, ay, a_raw, bx, by, b_raw):
        return math.nan, math.nan, math.nan, False
    a_theta, b_theta = wrap(a_raw), wrap(b_raw)
    ix, iy = inverse_xy(ax, ay, a_theta)
    i_theta = wrap(wrap(-a_theta))  # compose wraps inverse's wrapped angle again
    x, y = compose_xy(ix, iy, i_theta, bx, by)
    return x, y, wrap(i_theta + b_theta), True


@numba.njit(_POSE + _SIX, cache=True, nogil=True)
def compose_pose(
    ax: float, ay: float, a_raw: float, bx: float, by: float, b_raw: float
) -> tuple[float, float, float, bool]:
    """``se2.compose(a, b)`` as (x, y, theta, finite): a and b as read, angles unwrapped."""
    if not _finite(ax, ay, a_raw, bx, by, b_raw):
        return math.nan, math.nan, math.nan, False
    a_theta, b_theta = wrap(a_raw), wrap(b_raw)
    x, y = compose_xy(ax, ay, a_theta, bx, by)
    return x, y, wrap(a_theta + b_theta), True
