"""Routes through a particle's topology: Dijkstra over its edges, lengths in metres.

"Route to the gym" is the shortest path through the displayed particle's graph from the
newest node (where the robot is) to the node likeliest to carry that label.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from core.mapping.snapshot import ParticleSnapshot


@dataclass(frozen=True)
class Route:
    nodes: tuple[int, ...]
    length_m: float
    label: str | None = None


def shortest_path(
    positions_xy: np.ndarray, edges: Iterable[tuple[int, int]], start: int, goal: int
) -> Route | None:
    """Dijkstra from ``start`` to ``goal`` over undirected edges weighted by Euclidean length.

    ``positions_xy`` is (n, 2) in metres, indexed by node id. None when ``goal`` is not
    reachable.
    """
    neighbours: dict[int, list[tuple[int, float]]] = {}
    for i, j in edges:
        length = float(np.linalg.norm(positions_xy[i] - positions_xy[j]))
        neighbours.setdefault(i, []).append((j, length))
        neighbours.setdefault(j, []).append((i, length))
    distance, previous = {start: 0.0}, {}
    frontier = [(0.0, start)]
    while frontier:
        d, node = heapq.heappop(frontier)
        if node == goal:
            return Route(_walk_back(previous, goal), d)
        if d > distance[node]:
            continue
        for other, length in neighbours.get(node, ()):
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
    """The node with the highest probability of ``label`` among nodes language touched."""
    best = [
        (node.labels.get(label, 0.0), node.id)
        for node in particle.nodes
        if node.informative and label in node.labels
    ]
    return max(best)[1] if best else None


def route_to_label(particle: ParticleSnapshot, label: str) -> Route | None:
    """Shortest route from the newest node to the likeliest node of ``label``."""
    if not particle.nodes:
        return None
    goal = likeliest_node(particle, label.strip())
    if goal is None:
        return None
    route = shortest_path(
        particle.poses()[:, :2], ((e.i, e.j) for e in particle.edges), particle.nodes[-1].id, goal
    )
    return None if route is None else Route(route.nodes, route.length_m, label.strip())
