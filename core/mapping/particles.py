"""One hypothesis of the semantic graph (eq. 4), and resampling (eq. 23).

A particle owns its topology (edges), its Gaussian over poses (a ``PoseGraph``), its
Dirichlet counts (``NodeLabels``), its queue of anticipatory descriptions and its log
weight. ``copy()`` is deep: after resampling, siblings share nothing mutable.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from core.mapping.labels import NodeLabels
from core.mapping.pose_graph import PoseGraph

EdgeKind = Literal["temporal", "metric", "semantic"]


@dataclass(frozen=True)
class Edge:
    """An undirected edge i < j of the topology, with why it was added."""

    i: int
    j: int
    kind: EdgeKind

    @staticmethod
    def between(a: int, b: int, kind: EdgeKind) -> Edge:
        return Edge(min(a, b), max(a, b), kind)


class Particle:
    """Topology + pose Gaussian + label Dirichlets + anticipatory queue + weight."""

    def __init__(self, pose_graph: PoseGraph, labels: NodeLabels) -> None:
        self.pose_graph = pose_graph
        self.labels = labels
        self.edges: list[Edge] = []
        self._pairs: set[tuple[int, int]] = set()
        self._adjacent: dict[int, set[int]] = {}
        self.queue: list = []
        self.groundings: list = []  # descriptions applied so far, when and where
        self.log_weight = 0.0

    def has_edge(self, a: int, b: int) -> bool:
        return (min(a, b), max(a, b)) in self._pairs

    def add_edge(self, edge: Edge) -> None:
        self.edges.append(edge)
        self._pairs.add((edge.i, edge.j))
        self._adjacent.setdefault(edge.i, set()).add(edge.j)
        self._adjacent.setdefault(edge.j, set()).add(edge.i)

    def topology_key(self) -> frozenset[tuple[int, int]]:
        """The edge set, for grouping particles with identical topologies."""
        return frozenset(self._pairs)

    def unconnected(self, node: int, count: int) -> np.ndarray:
        """Mask (count,) of the nodes 0..count-1 that have no edge to ``node``."""
        mask = np.ones(count, dtype=bool)
        neighbours = [j for j in self._adjacent.get(node, ()) if j < count]
        mask[neighbours] = False
        return mask

    def copy(self) -> Particle:
        twin = Particle(self.pose_graph.copy(), self.labels.copy())
        twin.edges = list(self.edges)
        twin._pairs = set(self._pairs)
        twin._adjacent = {node: set(others) for node, others in self._adjacent.items()}
        twin.queue = list(self.queue)
        twin.groundings = list(self.groundings)
        twin.log_weight = self.log_weight
        return twin


def normalized_weights(log_weights: np.ndarray) -> np.ndarray:
    """Weights that sum to one from log weights, computed stably."""
    shifted = np.exp(log_weights - np.max(log_weights))
    return shifted / shifted.sum()


def effective_sample_size(weights: np.ndarray) -> float:
    """N_eff = 1 / sum(w^2) of normalized weights (eq. 23)."""
    return float(1.0 / np.sum(np.square(weights)))


def systematic_resample(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Indices of the particles to keep: one uniform draw, N evenly spaced pointers."""
    count = len(weights)
    positions = (rng.random() + np.arange(count)) / count
    cumulative = np.cumsum(weights)
    cumulative[-1] = 1.0
    return np.searchsorted(cumulative, positions, side="right")
