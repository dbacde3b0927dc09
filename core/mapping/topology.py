"""Routes and regions in a particle's topology: the one home of "where is the gym".

A *route* to a named place runs through the particle's edges (Dijkstra, metres along the
mean node poses) from the newest node, where the robot is, to the place's likeliest node:
among the nodes language touched (``NodeSnapshot.informative``), the one with the highest
probability of the label; ties go to the earliest node. The name is read as the guide
would say it (``canonical_label``: "the Elevator Lobby" is "elevator lobby").

A *region* is a connected set of nodes (through the particle's edges) sharing their
likeliest label. The guide's screen and the REST API both use these two functions, so they
never disagree.
"""

from __future__ import annotations

import heapq
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from core.errors import SemanticMapsError
from core.language.lexicon import canonical_label
from core.mapping.snapshot import ParticleSnapshot


class NoRoute(SemanticMapsError):
    """No route to that place: it was never described, or it is not connected."""


@dataclass(frozen=True)
class Route:
    """Node ids from ``nodes[0]`` (the robot) to ``nodes[-1]`` (the place), and the length."""

    nodes: tuple[int, ...]
    length_m: float
    label: str | None = None
    probability: float | None = None  # of ``label`` at the goal node


@dataclass(frozen=True)
class Region:
    """Connected nodes whose likeliest label is ``label``."""

    label: str
    nodes: tuple[int, ...]
    centroid_xy: tuple[float, float]
    probability: float  # mean probability of ``label`` over the nodes
    likeliest_node: int


def shortest_path(
    positions_xy: np.ndarray, edges: Iterable[tuple[int, int]], start: int, goal: int
) -> Route | None:
    """Dijkstra from ``start`` to ``goal`` over undirected edges weighted by Euclidean length.

    ``positions_xy`` is (n, 2) in metres, indexed by node id. None when ``goal`` is not
    reachable.
    """
    neighbours: dict[int, list[tuple[int, float]]] = defaultdict(list)
    for i, j in edges:
        length = float(np.linalg.norm(positions_xy[i] - positions_xy[j]))
        neighbours[i].append((j, length))
        neighbours[j].append((i, length))
    distance: dict[int, float] = {start: 0.0}
    previous: dict[int, int] = {}
    frontier = [(0.0, start)]
    while frontier:
        d, node = heapq.heappop(frontier)
        if node == goal:
            return Route(_walk_back(previous, goal), d)
        if d > distance[node]:
            continue
        for other, length in neighbours[node]:
            if d + length < distance.get(other, np.inf):
                distance[other], previous[other] = d + length, node
                heapq.heappush(frontier, (d + length, other))
    return None


def _walk_back(previous: dict[int, int], goal: int) -> tuple[int, ...]:
    path = [goal]
    while path[-1] in previous:
        path.append(previous[path[-1]])
    return tuple(reversed(path))


def likeliest_node(particle: ParticleSnapshot, label: str) -> int | None:
    """The node language touched with the highest probability of ``label`` (the earliest on
    a tie); None when no such node carries the label."""
    label = canonical_label(label)
    best = [
        (node.labels[label], -node.id)
        for node in particle.nodes
        if node.informative and label in node.labels
    ]
    return -max(best)[1] if best else None


def find_route(particle: ParticleSnapshot, to_label: str) -> Route:
    """The route from the newest node to the likeliest node of ``to_label``; NoRoute if none."""
    label = canonical_label(to_label)
    goal = likeliest_node(particle, label) if particle.nodes else None
    if goal is None:
        known = sorted({k for node in particle.nodes if node.informative for k in node.labels})
        raise NoRoute(
            f"no place called {to_label!r} has been described (known: "
            f"{', '.join(known) or 'none yet'})"
        )
    start = particle.nodes[-1].id
    route = shortest_path(
        particle.poses()[:, :2], ((e.i, e.j) for e in particle.edges), start, goal
    )
    if route is None:
        raise NoRoute(f"node {goal} ({label}) is not connected to the robot's node {start}")
    probability = particle.nodes[goal].labels[label]
    return Route(route.nodes, route.length_m, label, probability)


def labelled_regions(particle: ParticleSnapshot) -> list[Region]:
    """Connected nodes sharing their likeliest label, ordered by their first node."""
    labels = particle.most_likely_labels()
    parent = list(range(len(labels)))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for edge in particle.edges:
        if labels[edge.i] is not None and labels[edge.i] == labels[edge.j]:
            parent[root(edge.i)] = root(edge.j)
    groups: dict[int, list[int]] = defaultdict(list)
    for k, label in enumerate(labels):
        if label is not None:
            groups[root(k)].append(k)
    poses = particle.poses()
    regions = []
    for members in sorted(groups.values()):
        label = labels[members[0]]
        assert label is not None
        probabilities = [particle.nodes[k].labels[label] for k in members]
        centroid = poses[members, :2].mean(axis=0)
        regions.append(
            Region(
                label=label,
                nodes=tuple(members),
                centroid_xy=(float(centroid[0]), float(centroid[1])),
                probability=float(np.mean(probabilities)),
                likeliest_node=members[int(np.argmax(probabilities))],
            )
        )
    return regions
