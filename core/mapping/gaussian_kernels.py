"""3x3 Gaussian arithmetic of the verifier and the particle weights, compiled (numba).

A pose measurement's weight (``loop_closure.log_likelihood``, eq. 22) and gate (the
Mahalanobis distance in ``LoopClosureVerifier.verify``) rotate a covariance into the
reference frame (``covariances.to_reference``: J C J^T), solve the combined covariance
against the innovation and take its log determinant: a dozen numpy and LAPACK calls on 3x3
arrays, about 20 µs, computed for every distinct pose graph and measurement of a node.

These kernels are those calls' floats, bit for bit, as this machine's OpenBLAS computes
them (checked on random matrices and by the particle-state hashes of whole tours):
- a 3x3 matmul entry: fused multiply-adds from 0.0 over k = 0, 1, 2 (any operand layout);
- a 3-vector dot product: the same chain;
- LU with partial pivoting (getf2, left-looking): column j first takes the earlier columns'
  updates, a fused chain from 0.0 subtracted from each entry; the pivot is the first entry of
  largest magnitude; the column below it is multiplied by the pivot's reciprocal;
- the solve with those factors (getrs): forward substitution with the unit lower factor, then
  back substitution dividing by the diagonal, each update fma(-x_i, a_ki, b_k);
- slogdet: the sum of log |u_ii| in order.
A zero pivot reports failure: the caller then takes numpy's path (which raises as before).
Compiled when this module is imported (explicit signatures, cached next to it).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import types

from core.se2_kernels import fma

_MATRIX = types.Array(types.float64, 2, "A", readonly=True)
_VECTOR = types.Array(types.float64, 1, "A", readonly=True)
_SFMIN = np.finfo(np.float64).tiny  # LAPACK's safe minimum: below it, divide


@numba.njit(nogil=True, cache=True)
def _fused_product(a: np.ndarray, b: np.ndarray, b_transposed: bool) -> np.ndarray:
    """``a @ b`` (``a @ b.T`` when ``b_transposed``) of 3x3 matrices, each entry one fused
    chain from 0.0 in k order, as OpenBLAS rounds it."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc = fma(a[i, k], b[j, k] if b_transposed else b[k, j], acc)
            out[i, j] = acc
    return out


@numba.njit(types.float64[:, ::1](_MATRIX, types.float64), cache=True, nogil=True)
def rotated_covariance(covariance: np.ndarray, theta: float) -> np.ndarray:
    """``J @ covariance @ J.T``, J = [[c, -s, 0], [s, c, 0], [0, 0, 1]] at heading theta."""
    c, s = math.cos(theta), math.sin(theta)
    jacobian = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return _fused_product(_fused_product(jacobian, covariance, False), jacobian, True)


@numba.njit(nogil=True, cache=True)
def _lu(matrix: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray, bool]:
    """LU factors (in one array) and row order of ``scale * matrix``; False on a zero pivot."""
    a = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            a[i, j] = scale * matrix[i, j]
    order = np.arange(3)
    for j in range(3):
        for i in range(3):  # row i takes the earlier columns' updates (row 0 none: x - 0.0 = x)
            acc = 0.0
            for k in range(min(i, j)):
                acc = fma(a[i, k], a[k, j], acc)
            a[i, j] = a[i, j] - acc
        pivot = j
        for i in range(j + 1, 3):
            if abs(a[i, j]) > abs(a[pivot, j]):
                pivot = i
        if a[pivot, j] == 0.0 or not math.isfinite(a[pivot, j]):
            return a, order, False
        if pivot != j:
            for k in range(3):
                a[j, k], a[pivot, k] = a[pivot, k], a[j, k]
            order[j], order[pivot] = order[pivot], order[j]
        if abs(a[j, j]) >= _SFMIN:
            reciprocal = 1.0 / a[j, j]
            for i in range(j + 1, 3):
                a[i, j] = a[i, j] * reciprocal
        else:
            for i in range(j + 1, 3):
                a[i, j] = a[i, j] / a[j, j]
    return a, order, True


@numba.njit(nogil=True, cache=True)
def _quadratic(a: np.ndarray, order: np.ndarray, b: np.ndarray) -> float:
    """b @ solve(matrix, b) from the matrix's LU factors."""
    x = np.empty(3)
    for i in range(3):
        x[i] = b[order[i]]
    for i in range(3):
        for k in range(i + 1, 3):
            x[k] = fma(-x[i], a[k, i], x[k])
    for i in range(2, -1, -1):
        x[i] = x[i] / a[i, i]
        for k in range(i):
            x[k] = fma(-x[i], a[k, i], x[k])
    acc = 0.0
    for k in range(3):
        acc = fma(b[k], x[k], acc)
    return acc


@numba.njit(types.Tuple((types.float64, types.boolean))(_VECTOR, _MATRIX), cache=True)
def mahalanobis2(innovation: np.ndarray, covariance: np.ndarray) -> tuple[float, bool]:
    """``innovation @ np.linalg.solve(covariance, innovation)``; False: singular."""
    a, order, ok = _lu(covariance, 1.0)
    return (_quadratic(a, order, innovation) if ok else math.nan), ok


@numba.njit(
    types.Tuple((types.float64, types.float64, types.boolean))(_VECTOR, _MATRIX), cache=True
)
def gaussian_terms(innovation: np.ndarray, covariance: np.ndarray) -> tuple[float, float, bool]:
    """(``innovation @ solve(covariance, innovation)``, ``slogdet(2 pi covariance)[1]``,
    False when either matrix is singular)."""
    a, order, ok = _lu(covariance, 1.0)
    scaled, _, ok_scaled = _lu(covariance, 2.0 * math.pi)
    if not (ok and ok_scaled):
        return math.nan, math.nan, False
    log_det = 0.0
    for i in range(3):
        log_det += math.log(abs(scaled[i, i]))
    return _quadratic(a, order, innovation), log_det, True
