"""The g2o text format of a 2-D pose graph: ``VERTEX_SE2`` and ``EDGE_SE2`` lines.

``VERTEX_SE2 id x y theta`` (metres, radians, world frame); ``EDGE_SE2 i j dx dy dtheta``
then the upper triangle of the 3x3 information matrix, row-major: the measurement is T_i_j,
node j's pose in node i's frame, and the information is the inverse of its covariance.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

# keeps a singular covariance (an edge nothing constrains) invertible
REGULARIZER = 1e-12


@dataclass(frozen=True)
class G2oEdge:
    """A relative-pose constraint: ``T_i_j`` (dx, dy, dtheta) with its 3x3 covariance."""

    i: int
    j: int
    T_i_j: np.ndarray
    covariance: np.ndarray

    @property
    def information(self) -> np.ndarray:
        """The inverse covariance, shape (3, 3)."""
        return np.linalg.inv(self.covariance + REGULARIZER * np.eye(3))


def g2o_text(T_world_nodes: np.ndarray, edges: Sequence[G2oEdge]) -> str:
    """A pose graph as g2o text: one vertex per row of ``T_world_nodes`` (n, 3), then edges."""
    lines = [
        f"VERTEX_SE2 {k} {x:.9g} {y:.9g} {theta:.9g}"
        for k, (x, y, theta) in enumerate(T_world_nodes)
    ]
    for edge in edges:
        dx, dy, dtheta = edge.T_i_j
        info = edge.information
        upper = " ".join(f"{info[r, c]:.9g}" for r in range(3) for c in range(r, 3))
        lines.append(f"EDGE_SE2 {edge.i} {edge.j} {dx:.9g} {dy:.9g} {dtheta:.9g} {upper}")
    return "\n".join(lines) + "\n"
