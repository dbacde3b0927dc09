"""g2o text from node poses and edges: GTSAM's reader gets the same poses, measurements
and noise back."""

from __future__ import annotations

from pathlib import Path

import gtsam
import numpy as np

from core.formats.g2o import G2oEdge, g2o_text
from core.se2 import between

POSES = np.array([[0.0, 0.0, 0.0], [1.0, 0.2, 0.1], [2.0, 1.0, np.pi / 2]])
COVARIANCE = np.diag([0.01, 0.04, 0.0025])


def edges() -> list[G2oEdge]:
    return [
        G2oEdge(i, j, between(POSES[i], POSES[j]), COVARIANCE * (1 + i))
        for i, j in ((0, 1), (1, 2), (0, 2))
    ]


def test_text_lists_vertices_then_edges_with_the_information_upper_triangle() -> None:
    lines = g2o_text(POSES, edges()).splitlines()
    assert lines[0] == "VERTEX_SE2 0 0 0 0"
    assert lines[1] == "VERTEX_SE2 1 1 0.2 0.1"
    fields = lines[3].split()
    assert fields[:3] == ["EDGE_SE2", "0", "1"]
    info = [float(v) for v in fields[6:]]
    assert np.allclose(info, [100, 0, 0, 25, 0, 400])
    assert len(lines) == 6


def test_gtsam_reads_back_every_pose_measurement_and_noise(tmp_path: Path) -> None:
    path = tmp_path / "graph.g2o"
    path.write_text(g2o_text(POSES, edges()))
    graph, values = gtsam.readG2o(str(path), False)
    assert values.size() == len(POSES) and graph.size() == 3
    for k, (x, y, theta) in enumerate(POSES):
        pose = values.atPose2(k)
        assert np.allclose([pose.x(), pose.y(), pose.theta()], [x, y, theta], atol=1e-8)
    for factor, edge in zip((graph.at(n) for n in range(graph.size())), edges()):
        assert list(factor.keys()) == [edge.i, edge.j]
        measured = factor.measured()
        assert np.allclose([measured.x(), measured.y(), measured.theta()], edge.T_i_j, atol=1e-8)
        assert np.allclose(factor.noiseModel().covariance(), edge.covariance, rtol=1e-6)


def test_a_singular_covariance_still_writes_finite_information() -> None:
    edge = G2oEdge(0, 1, between(POSES[0], POSES[1]), np.zeros((3, 3)))
    assert np.isfinite(edge.information).all()
    assert np.isfinite([float(v) for v in g2o_text(POSES[:2], [edge]).split()[-6:]]).all()
