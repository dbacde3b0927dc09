"""Every node's marginal at once (``marginal_kernels``): the blocks of H⁻¹ equal a dense
inverse and GTSAM's per-key marginals, to rounding, on random graphs and on a real tour."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from core.config import EngineConfig
from core.mapping import marginal_kernels
from core.mapping.engine import Engine
from core.mapping.marginal_kernels import marginals
from core.mapping.pose_graph import Constraint, PoseGraph
from core.tours.io import TourReader
from core.tours.samples import resolve_tour


def _random_graph(rng: np.random.Generator, n: int, closures: int) -> np.ndarray:
    """Triplets (row, column, value) of A: a prior on node 0, a chain, random closures;
    each factor 3 rows over its nodes' 3 columns, dense random blocks."""
    triplets, row = [], 0
    pairs = [(0, 0)] + [(k, k + 1) for k in range(n - 1)]
    pairs += [tuple(sorted(rng.choice(n, 2, replace=False))) for _ in range(closures)]
    for i, j in pairs:
        for r in range(3):
            for node in sorted({i, j}):
                for c in range(3):
                    triplets.append((row + r, 3 * node + c, rng.normal() + 3.0 * (r == c)))
            triplets.append((row + r, 3 * n, rng.normal()))  # the right-hand side: skipped
        row += 3
    return np.array(triplets)


def test_the_blocks_are_those_of_the_dense_inverse() -> None:
    rng = np.random.default_rng(4)
    for n, closures in [(1, 0), (2, 0), (12, 4), (60, 25)]:
        triplets = _random_graph(rng, n, closures)
        A = np.zeros((int(triplets[:, 0].max()) + 1, 3 * n + 1))
        for r, c, v in triplets:
            A[int(r), int(c)] += v
        inverse = np.linalg.inv(A[:, :-1].T @ A[:, :-1])
        reference = np.array([inverse[3 * k : 3 * k + 3, 3 * k : 3 * k + 3] for k in range(n)])
        rows, cols = triplets[:, 0].astype(np.int64), triplets[:, 1].astype(np.int64)
        found = marginals(rows, cols, np.ascontiguousarray(triplets[:, 2]), n)
        np.testing.assert_allclose(
            found, reference, rtol=1e-8, atol=1e-12 * np.abs(reference).max()
        )


def test_a_refresh_gives_gtsams_per_key_marginals() -> None:
    """A graph of loops (every marginal recomputed at once after its closures) and a real
    tour's particles: the same marginals as iSAM2's key by key."""
    graphs = [_loops()]
    with TourReader(resolve_tour("offices")) as reader:
        engine = Engine(reader.header, EngineConfig(particles=2))
        for message in itertools.islice(reader, 3000):
            engine.feed(message)
    assert any(t.loop_closures for t in engine.timings)
    graphs += [p.pose_graph for p in engine.particles]
    for g in graphs:
        batch = g.current_marginals()
        per_key = np.array([g.marginal_covariance(k) for k in range(g.node_count)])
        scale = np.abs(per_key).max(axis=(1, 2))[:, None, None]
        assert np.all(np.abs(batch - per_key) <= 1e-9 * scale)


def test_past_its_size_a_refresh_asks_gtsam_key_by_key(monkeypatch: pytest.MonkeyPatch) -> None:
    """A graph larger than the kernel's ``MAX_NODES`` refreshes through GTSAM's per-key
    marginals (the kernel is never called), to the same marginals to rounding."""
    graph = _loops()
    batch = graph.current_marginals()
    monkeypatch.setattr(marginal_kernels, "MAX_NODES", graph.node_count - 1)

    def refused(*args: object) -> None:
        raise AssertionError("the kernel ran past MAX_NODES")

    monkeypatch.setattr(marginal_kernels, "marginals", refused)
    per_key = graph.current_marginals()
    scale = np.abs(per_key).max(axis=(1, 2))[:, None, None]
    assert np.all(np.abs(batch - per_key) <= 1e-9 * scale)


def _loops() -> PoseGraph:
    """A chain of 75 nodes round circles of 30, closed every 4 nodes after the first lap."""
    graph = PoseGraph(np.zeros(3))
    step, cov = np.array([1.0, 0.0, 2 * np.pi / 30 + 0.01]), np.diag([0.01, 0.02, 0.001])
    for j in range(1, 75):
        extra = []
        if j >= 30 and j % 4 == 0:
            extra = [Constraint(j - 30, j, np.array([0.05, -0.02, 0.01]), cov * 0.4)]
        graph.add_node(Constraint(j - 1, j, step, cov), extra)
    return graph
