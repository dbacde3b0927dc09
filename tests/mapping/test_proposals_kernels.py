"""The compiled world-frame covariances are numpy's stacked matmuls, float for float, where
this machine's BLAS fuses them (each entry a chain of fused multiply-adds from 0.0); and,
on any machine, the rotation R C R^T they stand for; the label weights are numpy's anywhere."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from core.mapping.proposals import label_weights, sample_edges, world_position_covariances


def _numpy(poses: np.ndarray, covariances: np.ndarray) -> np.ndarray:
    """The expression the kernel replaces."""
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    rotations = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    return rotations @ covariances[:, :2, :2] @ np.swapaxes(rotations, -1, -2)


def _random(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    poses = rng.normal(size=(n, 3)) * [20.0, 20.0, 3.0]
    poses[0, 2] = 0.0  # sine zero: signed zeros in the products
    root = rng.normal(size=(n, 3, 3)) * 0.3
    return poses, root @ np.swapaxes(root, 1, 2)


def _blas_fuses() -> bool:
    """Whether numpy's 2x2 matmul rounds a * b + c * d once here (a case where it differs)."""
    a, b = np.array([[1.0 / 3.0, 2.0 / 7.0]]), np.array([[3.0 / 11.0], [5.0 / 13.0]])
    fused = float(Fraction(a[0, 1]) * Fraction(b[1, 0]) + Fraction(a[0, 0] * b[0, 0]))
    return float((a @ b)[0, 0]) == fused != a[0, 0] * b[0, 0] + a[0, 1] * b[1, 0]


@pytest.mark.skipif(not _blas_fuses(), reason="this machine's BLAS does not fuse the matmul")
@pytest.mark.parametrize("n", [1, 2, 3, 40, 301])
def test_world_covariances_are_numpys_to_the_bit(n: int) -> None:
    poses, covariances = _random(n, n)
    got = world_position_covariances(poses, covariances)
    assert got.shape == (n, 2, 2) and got.tobytes() == _numpy(poses, covariances).tobytes()


def test_world_covariances_rotate_the_body_frame_ones() -> None:
    poses, covariances = _random(50, 3)
    got = world_position_covariances(poses[:, :], covariances[:, :, :])
    for pose, covariance, world in zip(poses, covariances, got):
        c, s = math.cos(pose[2]), math.sin(pose[2])
        rotation = np.array([[c, -s], [s, c]])
        assert world == pytest.approx(rotation @ covariance[:2, :2] @ rotation.T, abs=1e-12)
    views = world_position_covariances(np.asfortranarray(poses), covariances[::-1][::-1])
    assert views.tobytes() == got.tobytes()  # any layout: the same floats


def _numpy_label_weights(evidence: np.ndarray, penalty: float) -> np.ndarray:
    """The expression ``label_weights`` compiles."""
    informative = evidence.max(axis=1) > 0 if evidence.size else np.zeros(0, dtype=bool)
    weights = np.ones(evidence.shape[1])
    if informative.any():
        tops = np.argmax(evidence[informative], axis=1)
        share = np.bincount(tops, minlength=evidence.shape[1]) / informative.sum()
        weights = 1.0 / (1.0 + penalty * share)
    return weights


def test_label_weights_are_numpys_to_the_bit() -> None:
    rng = np.random.default_rng(11)
    for k in range(2000):
        rows, labels = int(rng.integers(0, 40)), int(rng.integers(0, 9))
        heard = rng.random((rows, 1)) < rng.random()
        evidence = np.round(rng.random((rows, labels)) * 4) / 2 * heard  # ties, silent rows
        if k % 7 == 0 and evidence.size:
            evidence[int(rng.integers(0, rows)), int(rng.integers(0, labels))] = np.nan
        if k % 5 == 0:
            evidence = np.asfortranarray(evidence)
        penalty = float(rng.uniform(0.0, 5.0))
        expected = _numpy_label_weights(evidence, penalty)
        assert label_weights(evidence, penalty).tobytes() == expected.tobytes()


def _numpy_draws(p: np.ndarray, eligible: np.ndarray, limit: int, rng) -> np.ndarray:
    """``sample_edges`` as numpy computed it before it was compiled."""
    chosen = np.flatnonzero((rng.random(len(p)) < p) & eligible)
    return chosen[np.argsort(-p[chosen], kind="stable")[:limit]]


def test_sampled_edges_and_the_random_stream_are_numpy_s() -> None:
    """Ties keep index order, NaN and zero are never drawn, a negative limit slices as numpy."""
    cases = np.random.default_rng(3)
    for trial in range(400):
        n = int(cases.integers(0, 300))
        p = (
            cases.choice([0.0, 0.25, 0.5, 1.0, 2.0, np.nan, np.inf], n)
            if trial % 2
            else (cases.random(n))
        )
        eligible = cases.random(n) < 0.7
        limit = int(cases.integers(-3, 8))
        ours, theirs = np.random.default_rng(trial), np.random.default_rng(trial)
        got = sample_edges(p, eligible, limit, ours)
        assert got.tolist() == _numpy_draws(p, eligible, limit, theirs).tolist()
        assert ours.random() == theirs.random()  # the same draws consumed
