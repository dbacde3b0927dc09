"""The compiled 3x3 Gaussian arithmetic (``gaussian_kernels``) gives numpy's and LAPACK's
floats where this machine's OpenBLAS fuses its products (checked, else skipped), and the same
quantities to rounding on any machine; a singular covariance falls back to numpy's path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.mapping.gaussian_kernels import gaussian_terms, mahalanobis2, rotated_covariance


def _cases(count: int, seed: int) -> list[tuple[np.ndarray, float, np.ndarray]]:
    """(covariance, heading, innovation): scales from 1e-5 to 10, like poses' (m, rad)."""
    rng = np.random.default_rng(seed)
    cases = []
    for k in range(count):
        scales = 10 ** rng.uniform(-5, 1, 3)
        root = rng.normal(size=(3, 3)) * scales[:, None]
        covariance = root @ root.T + np.diag(10 ** rng.uniform(-9, -3, 3))
        if k % 3 == 0:
            covariance = np.asfortranarray(covariance)
        if k % 4 == 0:
            covariance.flags.writeable = False  # matches hand out read-only covariances
        cases.append((covariance, float(rng.uniform(-4.0, 4.0)), rng.normal(size=3) * scales))
    return cases


def _numpy(covariance: np.ndarray, theta: float, innovation: np.ndarray) -> tuple:
    c, s = math.cos(theta), math.sin(theta)
    jacobian = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    rotated = jacobian @ covariance @ jacobian.T
    quadratic = innovation @ np.linalg.solve(rotated, innovation)
    return rotated, quadratic, np.linalg.slogdet(2 * math.pi * rotated)[1]


def _fuses() -> bool:
    """Whether numpy's small matmuls round a * b + c * d once here."""
    a, b = np.array([[1.0 / 3.0, 2.0 / 7.0]]), np.array([[3.0 / 11.0], [5.0 / 13.0]])
    return float((a @ b)[0, 0]) != a[0, 0] * b[0, 0] + a[0, 1] * b[1, 0]


@pytest.mark.skipif(not _fuses(), reason="this machine's BLAS does not fuse small products")
def test_the_same_floats_as_numpy_and_lapack() -> None:
    for covariance, theta, innovation in _cases(3000, 1):
        rotated, quadratic, log_det = _numpy(covariance, theta, innovation)
        got = rotated_covariance(covariance, theta)
        assert got.tobytes() == rotated.tobytes()
        assert gaussian_terms(innovation, got) == (quadratic, log_det, True)
        assert mahalanobis2(innovation, got) == (quadratic, True)


def test_the_same_quantities_to_rounding_on_any_machine() -> None:
    for covariance, theta, innovation in _cases(300, 2):
        rotated, quadratic, log_det = _numpy(covariance, theta, innovation)
        assert rotated_covariance(covariance, theta) == pytest.approx(rotated, rel=1e-12)
        terms = gaussian_terms(innovation, rotated)
        assert terms[0] == pytest.approx(quadratic, rel=1e-9) and terms[2]
        assert terms[1] == pytest.approx(log_det, rel=1e-9, abs=1e-9)


def test_a_singular_covariance_is_reported_not_computed() -> None:
    singular = np.diag([1.0, 0.0, 1.0])
    quadratic, log_det, regular = gaussian_terms(np.ones(3), singular)
    assert not regular and math.isnan(quadratic) and math.isnan(log_det)
    assert mahalanobis2(np.ones(3), np.full((3, 3), np.nan))[1] is False
