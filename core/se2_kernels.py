"""The arithmetic of ``core.se2``'s compose, inverse and transform_points, compiled (numba).

A pose's planar rotation is two products summed per coordinate. The numpy path this
replaces (``rotation(theta) @ xy``, a BLAS gemv) rounds each of those sums as one fused
multiply-add on this machine's OpenBLAS kernels: R @ v gives fma(R[i,0], v[0], R[i,1] * v[1]),
R.T @ v gives fma(R.T[i,1], v[1], R.T[i,0] * v[0]), each product added to 0.0 first (the sign
of a zero sum). Python 3.11 has no ``math.fma``; LLVM's
``llvm.fma`` is the correctly rounded fused operation on every machine (a library call where
the processor has none), so these kernels give numpy's floats here, bit for bit, without
numpy's per-call cost (arrays, a matrix, a BLAS call: about 6 µs a compose against under
1 µs). Angles stay in Python (``se2.wrap_angle``); cos and sin are the C library's, as
``math`` and numpy's scalar loops use. Compiled when this module is imported (explicit
signatures, cached next to it), so no call compiles during a node.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

_XY = "UniTuple(float64, 2)"
_POINTS = types.Array(types.float64, 2, "C")
_FROZEN_POINTS = types.Array(types.float64, 2, "C", readonly=True)  # frozen views


@intrinsic
def _fma_intrinsic(typingctx, a, b, c):  # type: ignore[no-untyped-def]
    """a * b + c rounded once (``llvm.fma.f64``); called as ``fma(a, b, c)`` in a kernel
    (numba passes the typing context)."""
    signature = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, sig, args):  # type: ignore[no-untyped-def]
        double = ir.DoubleType()
        fused = builder.module.declare_intrinsic(
            "llvm.fma", [double], ir.FunctionType(double, [double, double, double])
        )
        return builder.call(fused, args)

    return signature, codegen


# for kernels only (numba calls it; Python cannot)
fma: Callable[[float, float, float], float] = _fma_intrinsic  # type: ignore[assignment]


@numba.njit(f"{_XY}(float64, float64, float64, float64, float64)", cache=True, nogil=True)
def compose_xy(ax: float, ay: float, a_theta: float, bx: float, by: float) -> tuple[float, float]:
    """The position of compose(a, b): a's plus rotation(a_theta) @ (bx, by)."""
    c, s = math.cos(a_theta), math.sin(a_theta)
    return ax + fma(c, bx, (-s) * by + 0.0), ay + fma(s, bx, c * by + 0.0)


@numba.njit(f"{_XY}(float64, float64, float64)", cache=True, nogil=True)
def inverse_xy(x: float, y: float, theta: float) -> tuple[float, float]:
    """The position of inverse(a): -(rotation(theta).T @ (x, y))."""
    c, s = math.cos(theta), math.sin(theta)
    return -fma(s, y, c * x + 0.0), -fma(c, y, (-s) * x + 0.0)


@numba.njit(
    [_POINTS(points, *(types.float64,) * 4) for points in (_POINTS, _FROZEN_POINTS)],
    cache=True,
    nogil=True,
)
def transform_xy(points: np.ndarray, x: float, y: float, c: float, s: float) -> np.ndarray:
    """``points @ R.T + (x, y)`` for C-contiguous points (n, 2), R = [[c, -s], [s, c]].

    numpy's matmul is OpenBLAS's: gemm rounds each entry as fma(p1, R.T[1, j], p0 *
    R.T[0, j]) from 0.0, a single row (gemv) as fma(p0, R.T[0, j], p1 * R.T[1, j]); the
    translation is a second rounding, as numpy's add."""
    out = np.empty((points.shape[0], 2))
    if points.shape[0] == 1:
        p0, p1 = points[0, 0], points[0, 1]
        out[0, 0] = fma(p0, c, p1 * -s + 0.0) + x
        out[0, 1] = fma(p0, s, p1 * c + 0.0) + y
        return out
    for i in range(points.shape[0]):
        p0, p1 = points[i, 0], points[i, 1]
        out[i, 0] = fma(p1, -s, p0 * c + 0.0) + x
        out[i, 1] = fma(p1, c, p0 * s + 0.0) + y
    return out
