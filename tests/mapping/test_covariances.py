"""Covariances of chained planar steps: the adjoint moves uncertainty along the lever arm."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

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


def _numpy_chained(ab: np.ndarray, T_b_c: np.ndarray, bc: np.ndarray) -> np.ndarray:
    """The numpy expression the compiled pass replaces."""
    moved = adjoint(inverse(T_b_c))
    return moved @ ab @ moved.T + bc


def _gemm_fuses() -> bool:
    """Whether numpy's 3x3 matmul rounds each entry as a fused chain here (a row and column
    where the fused and the plain sums differ)."""
    row = [0.4116305363741328, 1.0425133694426776, -0.12853466294403426]
    column = [-0.9217253762584194, -1.009618183538736, 0.5408455846858077]
    a, b = np.zeros((3, 3)), np.zeros((3, 3))
    a[0], b[:, 0] = row, column
    plain = (row[0] * column[0] + row[1] * column[1]) + row[2] * column[2]
    return float((a @ b)[0, 0]) != plain


spread = st.floats(-3.0, 3.0)
pose = st.tuples(st.floats(-50.0, 50.0), st.floats(-50.0, 50.0), st.floats(-7.0, 7.0))


@pytest.mark.skipif(not _gemm_fuses(), reason="this machine's BLAS does not fuse the 3x3 matmul")
@given(st.lists(spread, min_size=9, max_size=9), st.lists(spread, min_size=9, max_size=9), pose)
def test_chained_gives_the_numpy_expressions_floats(ab: list, bc: list, T: tuple) -> None:
    root_ab, root_bc = np.array(ab).reshape(3, 3), np.array(bc).reshape(3, 3)
    for sigma_ab in (root_ab @ root_ab.T, np.zeros((3, 3)), np.asfortranarray(root_ab.T @ root_ab)):
        sigma_bc, T_b_c = root_bc @ root_bc.T, np.array(T)
        expected = _numpy_chained(sigma_ab, T_b_c, sigma_bc)
        assert chained(sigma_ab, T_b_c, sigma_bc).tobytes() == expected.tobytes()


def test_chained_of_other_shapes_keeps_numpys_broadcast_and_errors() -> None:
    T_b_c = np.array([1.0, -2.0, 0.5])
    diagonal = np.full(3, 0.1)  # broadcast over rows, as numpy's add
    assert np.array_equal(
        chained(np.eye(3), T_b_c, diagonal), _numpy_chained(np.eye(3), T_b_c, diagonal)
    )
    with pytest.raises(ValueError):
        chained(np.eye(3), [np.nan, 0.0, 0.0], np.eye(3))
