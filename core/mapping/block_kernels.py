"""3x3 block products for the compiled graph arithmetic (numba): the marginals' block
Cholesky and Takahashi recursion (``marginal_kernels``) and the relative priors' Jacobian
products (``relative_priors``). Each entry is summed in index order (not numpy's BLAS
order: ``gaussian_kernels`` reproduces that where numpy's floats must be matched)."""

from __future__ import annotations

import numba
import numpy as np


# inlined where called: ``ta`` and ``tb`` are constants there, so each call's loop is
# specialised (the same products and sums, in the same order)
@numba.njit(cache=True, nogil=True, inline="always")
def add_product(
    out: np.ndarray, a: np.ndarray, b: np.ndarray, sign: float, ta: bool, tb: bool
) -> None:
    """out += sign * op(a) @ op(b) for 3x3 blocks, op the transpose where ``ta`` / ``tb``."""
    for i in range(3):
        for j in range(3):
            t = 0.0
            for k in range(3):
                t += (a[k, i] if ta else a[i, k]) * (b[j, k] if tb else b[k, j])
            out[i, j] += sign * t


@numba.njit(cache=True, nogil=True)
def product(a: np.ndarray, b: np.ndarray, tb: bool) -> np.ndarray:
    """a @ b, or a @ b.T where ``tb``, for 3x3 blocks (any layout)."""
    out = np.zeros((3, 3))
    add_product(out, a, b, 1.0, False, tb)
    return out
