"""The scalar arithmetic of ``core.se2``'s compose and inverse, compiled (numba).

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
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

_XY = "UniTuple(float64, 2)"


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
