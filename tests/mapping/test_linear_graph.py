"""The whitened Jacobian built here (``linear_graph``) is GTSAM's: H = AᵀA of a between
factor and of a prior equals what GTSAM's ``linearize`` gives, to rounding, at any poses
and measurements (near-zero rotations of the error included); a graph's table of factors
is its own after ``copy``."""

from __future__ import annotations

import itertools

import gtsam
import numpy as np
import pytest

from core.config import EngineConfig
from core.mapping.engine import Engine
from core.mapping.linear_graph import ANCHOR, FactorTable, whitened_jacobian
from core.mapping.marginal_kernels import marginals
from core.mapping.pose_graph import Constraint, PoseGraph
from core.tours.io import TourReader
from core.tours.samples import resolve_tour


def _ours(poses: np.ndarray, i: int, T: np.ndarray, covariance: np.ndarray) -> np.ndarray:
    rows, cols, values = whitened_jacobian(
        poses, np.array([[i, 1]]), T[None].copy(), covariance[None].copy()
    )
    A = np.zeros((3, 6))
    A[rows, cols] = values
    return A if i != ANCHOR else A[:, 3:]


@pytest.mark.parametrize("seed", range(6))
def test_the_information_is_gtsams(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for trial in range(40):
        root = rng.normal(0.0, 0.1, (3, 3))
        covariance = root @ root.T + 1e-3 * np.eye(3)
        poses = rng.normal(0.0, 3.0, (2, 3))
        T = rng.normal(0.0, 2.0, 3)
        if trial % 2:  # an almost exact measurement: the error's rotation near zero
            exact = gtsam.Pose2(*poses[0]).between(gtsam.Pose2(*poses[1]))
            T = np.array([exact.x(), exact.y(), exact.theta()]) + rng.normal(0.0, 1e-9, 3)
        noise = gtsam.noiseModel.Gaussian.Covariance(covariance)
        values = gtsam.Values()
        values.insert(0, gtsam.Pose2(*poses[0]))
        values.insert(1, gtsam.Pose2(*poses[1]))
        factors = [
            (0, gtsam.BetweenFactorPose2(0, 1, gtsam.Pose2(*T), noise)),
            (ANCHOR, gtsam.PriorFactorPose2(1, gtsam.Pose2(*T), noise)),
        ]
        for i, factor in factors:
            A = factor.linearize(values).jacobian()[0]
            ours = _ours(poses, i, T, covariance)
            information = A.T @ A
            assert np.abs(ours.T @ ours - information).max() <= 1e-11 * np.abs(information).max()


def test_a_refresh_from_it_is_one_from_gtsams_linearization() -> None:
    """A real tour's particles: the marginal kernel on this Jacobian and on GTSAM's
    ``linearize`` + ``sparseJacobian_`` give the same marginals to rounding."""
    with TourReader(resolve_tour("offices")) as reader:
        engine = Engine(reader.header, EngineConfig(particles=2))
        for message in itertools.islice(reader, 3000):
            engine.feed(message)
    assert any(t.loop_closures for t in engine.timings)
    for particle in engine.particles:
        graph, isam = particle.pose_graph, particle.pose_graph._isam
        n, point = graph.node_count, isam.getLinearizationPoint()
        triplets = isam.getFactorsUnsafe().linearize(point).sparseJacobian_()
        by_row = np.argsort(triplets[0], kind="stable")
        rows, cols = (np.ascontiguousarray(triplets[k, by_row] - 1, np.int64) for k in (0, 1))
        theirs = marginals(rows, cols, np.ascontiguousarray(triplets[2, by_row]), n)
        ours = marginals(*graph._table.triplets(gtsam.utilities.extractPose2(point)), n)
        scale = np.abs(theirs).max(axis=(1, 2))[:, None, None]
        assert np.all(np.abs(ours - theirs) <= 1e-9 * scale)


def test_a_copys_table_is_its_own() -> None:
    graph, cov = PoseGraph(np.zeros(3)), np.diag([0.01, 0.01, 0.001])
    for j in range(1, 20):  # past the table's first capacity (16)
        graph.add_node(Constraint(j - 1, j, np.array([1.0, 0.0, 0.1]), cov))
    twin = graph.copy()
    twin.add_constraints([Constraint(2, 19, np.array([0.0, 1.0, 0.0]), cov)])
    assert (graph._table.count, twin._table.count) == (20, 21)  # the anchor and the edges
    assert graph._table.nodes[:20].tolist() == [[ANCHOR, 0]] + [[j - 1, j] for j in range(1, 20)]
    for g in (graph, twin):  # each refresh reads its own factors: GTSAM's marginals
        per_key = np.array([g.marginal_covariance(k) for k in range(g.node_count)])
        scale = np.abs(per_key).max(axis=(1, 2))[:, None, None]
        assert np.all(np.abs(g.current_marginals() - per_key) <= 1e-9 * scale)


def test_an_empty_table_has_no_rows() -> None:
    rows, cols, values = FactorTable().triplets(np.zeros((0, 3)))
    assert len(rows) == len(cols) == len(values) == 0
