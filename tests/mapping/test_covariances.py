"""Covariances of chained planar steps: the adjoint moves uncertainty along the lever arm."""

from __future__ import annotations

import numpy as np
import pytest

from core.mapping.covariances import adjoint, chained
from core.se2 import compose, inverse


def test_heading_uncertainty_swings_the_far_end_sideways() -> None:
    """A heading sigma of 0.1 rad at a, then 2 m straight ahead: 0.2 m sideways at c."""
    at_a = np.diag([0.0, 0.0, 0.1**2])
    at_c = chained(at_a, np.array([2.0, 0.0, 0.0]), np.zeros((3, 3)))
    assert np.sqrt(at_c[1, 1]) == pytest.approx(0.2)
    assert at_c[0, 0] == pytest.approx(0.0) and at_c[2, 2] == pytest.approx(0.01)


def test_chained_matches_sampled_compositions() -> None:
    rng = np.random.default_rng(3)
    T_a_b, T_b_c = np.array([1.0, -0.5, 0.7]), np.array([1.5, 0.4, -1.1])
    sigma_ab, sigma_bc = np.diag([0.02, 0.01, 0.003]), np.diag([0.01, 0.03, 0.002])
    errors = []
    for _ in range(20000):
        xi_ab, xi_bc = (
            rng.multivariate_normal(np.zeros(3), sigma_ab),
            rng.multivariate_normal(np.zeros(3), sigma_bc),
        )
        # small perturbations: T * Exp(xi) ~ T * (xi as a pose)
        noisy = compose(compose(compose(T_a_b, xi_ab), T_b_c), xi_bc)
        errors.append(compose(inverse(compose(T_a_b, T_b_c)), noisy))
    sampled = np.cov(np.array(errors).T)
    assert np.allclose(chained(sigma_ab, T_b_c, sigma_bc), sampled, atol=2e-3)


def test_adjoint_of_identity_is_identity() -> None:
    assert np.array_equal(adjoint(np.zeros(3)), np.eye(3))
