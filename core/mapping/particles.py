"""One hypothesis of the semantic graph (eq. 4), and resampling (eq. 23).

A particle owns its topology (edges), its Gaussian over poses (a ``PoseGraph``), its
Dirichlet counts (``NodeLabels``), its queue of anticipatory descriptions and its log
weight. ``copy()`` is deep: after resampling, siblings share nothing mutable.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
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
        self._pair_list: list[tuple[int, int]] = []  # (i, j) of ``edges``, in their order
        # neighbours per node, immutable sets: a copy shares them (``copy`` is shallow here)
        self._adjacent: dict[int, frozenset[int]] = {}
        self.queue: list = []
        self.groundings: list = []  # descriptions applied so far, when and where
        self.log_weight = 0.0
        self.graph_shared = False  # another particle holds this same pose graph

    def writable_pose_graph(self) -> PoseGraph:
        """The pose graph, first made this particle's own if siblings share it."""
        if self.graph_shared:
            self.pose_graph, self.graph_shared = self.pose_graph.copy(), False
        return self.pose_graph

    def has_edge(self, a: int, b: int) -> bool:
        return (min(a, b), max(a, b)) in self._pairs

    def add_edge(self, edge: Edge) -> None:
        self.edges.append(edge)
        self._pairs.add((edge.i, edge.j))
        self._pair_list.append((edge.i, edge.j))
        self._adjacent[edge.i] = self._adjacent.get(edge.i, frozenset()) | {edge.j}
        self._adjacent[edge.j] = self._adjacent.get(edge.j, frozenset()) | {edge.i}

    def edge_pairs(self) -> tuple[tuple[int, int], ...]:
        """``(e.i, e.j)`` of every edge, in the order of ``edges``."""
        return tuple(self._pair_list)

    def topology_key(self) -> frozenset[tuple[int, int]]:
        """The edge set, for grouping particles with identical topologies."""
        return frozenset(self._pairs)

    def unconnected(self, node: int, count: int) -> np.ndarray:
        """Mask (count,) of the nodes 0..count-1 that have no edge to ``node``."""
        mask = np.ones(count, dtype=bool)
        neighbours = [j for j in self._adjacent.get(node, ()) if j < count]
        if neighbours:  # a new node's only edge is to its predecessor, beyond ``count``
            mask[neighbours] = False
        return mask

    def copy(self, share_pose_graph: bool = False) -> Particle:
        """A deep copy; with ``share_pose_graph`` both hold the one graph, copy-on-write."""
        graph = self.pose_graph if share_pose_graph else self.pose_graph.copy()
        twin = Particle(graph, self.labels.copy())
        twin.graph_shared = self.graph_shared = share_pose_graph or self.graph_shared
        twin.edges = list(self.edges)
        twin._pairs = set(self._pairs)
        twin._pair_list = list(self._pair_list)
        twin._adjacent = dict(self._adjacent)  # frozensets: nothing mutable is shared
        twin.queue = list(self.queue)
        twin.groundings = list(self.groundings)
        twin.log_weight = self.log_weight
        return twin


def mark_shared(particles: Sequence[Particle]) -> None:
    """Set ``graph_shared`` from who holds which graph (after resampling drops particles)."""
    holders: dict[int, int] = {}
    for particle in particles:
        holders[id(particle.pose_graph)] = holders.get(id(particle.pose_graph), 0) + 1
    for particle in particles:
        particle.graph_shared = holders[id(particle.pose_graph)] > 1


def merge_states(particles: Sequence[Particle]) -> None:
    """Copy-on-write across objects: particles whose graphs are distinct objects in one
    state (``PoseGraph.state_key``, the same updates: the same floats) and hold the same
    cache of marginals hold the first of them from now on, so the state is updated once.
    (Each particle starts with its own graph, and resampling copies share only within
    one object.)"""
    first: dict[tuple, PoseGraph] = {}
    for particle in particles:
        graph = particle.pose_graph
        particle.pose_graph = first.setdefault(graph.cache_key(), graph)
    mark_shared(particles)


def split_writers(particles: Sequence[Particle], writes: Sequence[Hashable]) -> list[int]:
    """Copy-on-write for a batch: particles sharing a graph that will write different
    things (``writes[k]``, equal when the writes are) get their own copy first. Returns one
    particle index per distinct graph: apply its write there and every holder has it."""
    by_graph: dict[int, dict[Hashable, list[int]]] = {}
    for k, (particle, write) in enumerate(zip(particles, writes)):
        by_graph.setdefault(id(particle.pose_graph), {}).setdefault(write, []).append(k)
    writers = []
    for groups in by_graph.values():
        for n, members in enumerate(groups.values()):
            graph = particles[members[0]].pose_graph
            graph = graph if n == 0 else graph.copy()
            for k in members:
                particles[k].pose_graph, particles[k].graph_shared = graph, len(members) > 1
            writers.append(members[0])
    return sorted(writers)


def normalized_weights(log_weights: np.ndarray) -> np.ndarray:
    """Weights that sum to one from log weights, computed stably."""
    shifted = np.exp(log_weights - np.max(log_weights))
    return shifted / shifted.sum()


def effective_sample_size(weights: np.ndarray) -> float:
    """N_eff = 1 / sum(w^2) of normalized weights (eq. 23)."""
    return float(1.0 / np.sum(np.square(weights)))


def systematic_resample(weights: np.ndarray, offset: float) -> np.ndarray:
    """Indices of the particles to keep: N evenly spaced pointers from ``offset``, a
    uniform draw in [0, 1)."""
    count = len(weights)
    positions = (offset + np.arange(count)) / count
    cumulative = np.cumsum(weights)
    cumulative[-1] = 1.0
    return np.searchsorted(cumulative, positions, side="right")
