"""Loop-closure proposals: eqs. 6-8 (distance) and 9-10 (semantic) against hand values."""

from __future__ import annotations

import numpy as np
import pytest

from core.mapping.proposals import (
    _NORMAL_W,
    _NORMAL_X,
    distance_probabilities,
    label_weights,
    sample_edges,
    semantic_probabilities,
    world_position_covariances,
)

TIGHT = np.eye(2) * 1e-10


@pytest.mark.parametrize("d", [0.0, 1.0, 2.0, 5.0, 10.0])
def test_certain_positions_give_eq7(d: float) -> None:
    p = distance_probabilities(np.zeros(2), TIGHT, np.array([[d, 0.0]]), TIGHT[None], 0.2)
    assert p[0] == pytest.approx(1.0 / (1.0 + 0.2 * d**2), rel=1e-6)


def test_uncertainty_spreads_the_distance() -> None:
    far = np.array([[10.0, 0.0]])
    certain = distance_probabilities(np.zeros(2), TIGHT, far, TIGHT[None], 0.2)[0]
    uncertain = distance_probabilities(np.zeros(2), np.eye(2) * 25, far, TIGHT[None], 0.2)[0]
    # E[1/(1+0.2 d^2)], d ~ N(10, 5): Monte Carlo reference
    d = np.random.default_rng(0).normal(10.0, 5.0, 400_000)
    assert uncertain == pytest.approx(np.mean(1 / (1 + 0.2 * d**2)), rel=0.01)
    assert uncertain > 2 * certain


def test_covariances_rotate_into_the_world() -> None:
    body = np.diag([4.0, 1.0, 0.1])[None]
    world = world_position_covariances(np.array([[0.0, 0.0, np.pi / 2]]), body)
    np.testing.assert_allclose(world[0], np.diag([1.0, 4.0]), atol=1e-12)


def test_semantic_similarity_and_the_frequent_label_penalty() -> None:
    evidence = np.array(
        [[1.0, 0, 0], [0.5, 0, 0], [0, 1.0, 0], [0, 0, 0], [0, 1.0, 0], [0, 1.0, 0], [0, 1.0, 0]]
    )  # label 1 (hallway) on four nodes
    flat = np.ones(3)
    # same label: cosine 1, times the evidence strength of each node (node 1 heard half)
    np.testing.assert_allclose(semantic_probabilities(evidence, 0, flat)[:4], [1, 0.5, 0, 0])
    weights = label_weights(evidence, penalty=1.0)
    np.testing.assert_allclose(weights, [1 / (1 + 2 / 6), 1 / (1 + 4 / 6), 1.0])
    mixed = np.array([[1.0, 1.0, 0], [1.0, 0, 0], [0, 1.0, 0]])
    p = semantic_probabilities(mixed, 0, np.array([1.0, 0.25, 1.0]))
    assert p[1] > p[2]  # sharing the rare label counts more than sharing the common one


def test_sampling_takes_likeliest_first_within_the_limit() -> None:
    rng = np.random.default_rng(0)
    p = np.array([1.0, 1.0, 1.0, 0.0])
    chosen = sample_edges(p, np.array([True, False, True, True]), limit=5, rng=rng)
    assert sorted(chosen.tolist()) == [0, 2]
    assert len(sample_edges(np.ones(10), np.ones(10, dtype=bool), limit=3, rng=rng)) == 3


def test_distance_probabilities_are_the_formula_as_written_to_the_bit() -> None:
    """The compiled quadrature integrand is numpy's ``1 / (1 + γ d²)``, float for float."""
    rng = np.random.default_rng(7)
    for n in (1, 7, 80, 301):
        xy_old = rng.normal(size=(n, 2)) * 30.0
        xy_old[0] = 0.0  # on top of the new node: the direction falls back to +x
        root = rng.normal(size=(n, 2, 2)) * 0.3
        cov_old = root @ np.swapaxes(root, 1, 2)  # positive semi-definite
        cov_new = np.diag(rng.uniform(0.0, 4.0, 2))
        delta = xy_old
        mu = np.linalg.norm(delta, axis=1)
        direction = np.divide(
            delta, mu[:, None], out=np.tile([1.0, 0.0], (n, 1)), where=mu[:, None] > 1e-9
        )
        combined = cov_old + cov_new
        sigma = np.sqrt(np.einsum("ni,nij,nj->n", direction, combined, direction))
        d = mu[:, None] + sigma[:, None] * _NORMAL_X[None, :]
        expected = (1.0 / (1.0 + 0.2 * d**2)) @ _NORMAL_W
        got = distance_probabilities(np.zeros(2), cov_new, xy_old, cov_old, 0.2)
        assert np.all(np.isfinite(got)) and got.tobytes() == expected.tobytes()
