"""A particle's topology as the grounding model walks it: positions, edges, shortest paths.

``GroundingGraph`` holds node positions (world metres) and undirected edges with their
lengths and directions (radians, REP-103); ``shortest_path_tree`` is Dijkstra from one node
(distances, predecessors, the first step and the turning along each path) and
``astar_path`` one shortest path by A* with the Euclidean heuristic, as in the paper.
``path_run``, ``lane`` and ``within`` are the places the robot's path shows: the straight
run of nodes through one node, every node along that run's axis (the whole hallway, also
where the robot came back into it), and the nodes near any of a set; ``way_ahead`` the
nodes along the line a robot faces, up to where the way ends.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import ClassVar

import numpy as np

from core.language.graph_kernels import any_within, dijkstra, dijkstra_many, edge_arrays
from core.language.place_kernels import lane_mask, run_mask
from core.se2 import wrap_angle

PLACE_TURN_RAD = math.radians(40.0)  # a run of the path ends where the path turns
PLACE_REACH_M = 20.0  # ... or this far along it
LANE_HALF_WIDTH_M = 1.0  # half a hallway: nodes this close to a run's axis are in it
# The way ahead (``way_ahead``): nodes within this of the line the robot faces, the band
# widening by WAY_SPREAD per metre ahead (heading noise), up to the first gap of WAY_GAP_M
# along it (more than a node spacing: the way ends there).
WAY_HALF_WIDTH_M = 3.0
WAY_SPREAD = 0.1
WAY_GAP_M = 6.0


@dataclass(frozen=True)
class GroundingGraph:
    """A particle's topology for grounding: node positions ``xy_m (n, 2)``, undirected edges.

    ``neighbours[i]`` holds ``(j, length_m, direction_rad)`` for every edge at node i, in
    the order of ``edges``; ``csr`` the same as arrays (``graph_kernels.edge_arrays``);
    optional ``heading_rad (n,)`` are the nodes' poses' headings.
    """

    xy_m: np.ndarray
    edges: tuple[tuple[int, int], ...]
    heading_rad: np.ndarray | None = None
    csr: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] = field(
        init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        xy = np.array(self.xy_m, dtype=float).reshape(-1, 2)
        xy.setflags(write=False)
        object.__setattr__(self, "xy_m", xy)
        edges, csr = edge_arrays(xy, self.edges)  # kept for equal graphs
        object.__setattr__(self, "edges", edges)
        object.__setattr__(self, "csr", csr)

    @property
    def n_nodes(self) -> int:
        return len(self.xy_m)

    @cached_property
    def neighbours(self) -> tuple[tuple[tuple[int, float, float], ...], ...]:
        """Per node, ``(j, length_m, direction_rad)`` of its edges (``csr`` as tuples)."""
        indptr, target, length, angle = (a.tolist() for a in self.csr)
        return tuple(
            tuple(zip(target[a:b], length[a:b], angle[a:b]))
            for a, b in zip(indptr[:-1], indptr[1:])
        )


@dataclass(frozen=True)
class ShortestPathTree:
    """Dijkstra from ``source``: ``dist_m (n,)`` (inf if unreachable), ``prev (n,)`` (-1 at
    the source and unreachable nodes), ``first (n,)`` the node after the source on the path,
    ``turn_rad (n,)`` Σ|turn| at the interior nodes of the path source → node."""

    source: int
    dist_m: np.ndarray
    prev: np.ndarray
    first: np.ndarray
    turn_rad: np.ndarray
    ARRAYS: ClassVar[tuple[str, ...]] = ("dist_m", "prev", "first", "turn_rad")


def shortest_path_tree(graph: GroundingGraph, source: int) -> ShortestPathTree:
    """Dijkstra's shortest paths from ``source`` to every node (compiled:
    ``graph_kernels.dijkstra``, the same arrays as ``reference_shortest_path_tree``)."""
    n = graph.n_nodes
    if not -n <= source < n:
        raise IndexError(f"source {source} is not a node of {n}")
    dist, prev, first, turn = dijkstra(*graph.csr, int(source) % n)
    return ShortestPathTree(source, dist, prev, first, turn)


@dataclass(frozen=True)
class ShortestPathForest:
    """``ShortestPathTree``s from several ``sources (L,)``, their arrays stacked (L, n)."""

    sources: np.ndarray
    dist_m: np.ndarray
    prev: np.ndarray
    first: np.ndarray
    turn_rad: np.ndarray

    @staticmethod
    def of(trees: list[ShortestPathTree]) -> ShortestPathForest:
        stacked = (np.stack([getattr(t, a) for t in trees]) for a in ShortestPathTree.ARRAYS)
        return ShortestPathForest(np.array([tree.source for tree in trees]), *stacked)


def shortest_path_forest(graph: GroundingGraph, sources: np.ndarray) -> ShortestPathForest:
    """``shortest_path_tree`` from each of ``sources`` (nodes 0..n-1), in one compiled call."""
    sources = np.asarray(sources, dtype=np.int64).reshape(-1)
    if len(sources) and not (0 <= sources.min() and sources.max() < graph.n_nodes):
        raise IndexError(f"sources {sources} are not all nodes of {graph.n_nodes}")
    return ShortestPathForest(sources, *dijkstra_many(*graph.csr, sources))


def reference_shortest_path_tree(graph: GroundingGraph, source: int) -> ShortestPathTree:
    """``shortest_path_tree`` in Python: the reference the compiled search is tested by."""
    n = graph.n_nodes
    dist, prev, first = [math.inf] * n, [-1] * n, [-1] * n
    turn, arrive = [0.0] * n, [0.0] * n  # arrive: direction of the last edge into the node
    done = [False] * n
    dist[source] = 0.0
    heap = [(0.0, source)]
    while heap:
        d, u = heapq.heappop(heap)
        if done[u]:
            continue
        done[u] = True
        for v, length, angle in graph.neighbours[u]:
            if done[v] or d + length >= dist[v]:
                continue
            dist[v], prev[v], arrive[v] = d + length, u, angle
            first[v] = v if u == source else first[u]
            turn[v] = 0.0 if u == source else turn[u] + abs(wrap_angle(angle - arrive[u]))
            heapq.heappush(heap, (dist[v], v))
    return ShortestPathTree(source, np.array(dist), np.array(prev), np.array(first), np.array(turn))


def astar_path(graph: GroundingGraph, start: int, goal: int) -> list[int] | None:
    """Shortest path ``[start, ..., goal]`` by A* with the Euclidean heuristic (None if none)."""
    xy = graph.xy_m
    goal_xy = (float(xy[goal, 0]), float(xy[goal, 1]))

    def h(i: int) -> float:
        return math.hypot(xy[i, 0] - goal_xy[0], xy[i, 1] - goal_xy[1])

    cost, came = {start: 0.0}, {start: -1}
    heap, closed = [(h(start), start)], set()
    while heap:
        _, u = heapq.heappop(heap)
        if u == goal:
            path = [u]
            while came[path[-1]] != -1:
                path.append(came[path[-1]])
            return path[::-1]
        if u in closed:
            continue
        closed.add(u)
        for v, length, _ in graph.neighbours[u]:
            g = cost[u] + length
            if v not in closed and g < cost.get(v, math.inf):
                cost[v], came[v] = g, u
                heapq.heappush(heap, (g + h(v), v))
    return None


def path_run(
    xy: np.ndarray, node: int, reach_m: float = PLACE_REACH_M, headings: np.ndarray | None = None
) -> np.ndarray:
    """The place (n,) bool that node ``node`` of a path ``xy (n, 2)`` lies in, as far as
    the path shows it: the run of consecutive nodes either side of it, up to where the
    direction of travel turns by more than ``PLACE_TURN_RAD`` from the direction there, or
    ``reach_m`` away. In a hallway that is the hallway; a turn through a doorway leaves it.
    ``headings`` are ``step_headings(xy)`` when the caller has them already (compiled:
    ``place_kernels.run_mask``, the same as ``reference_path_run``)."""
    if not 0 <= node < len(xy):
        return reference_path_run(xy, node, reach_m)
    heading = step_headings(xy) if headings is None else headings
    points = np.ascontiguousarray(xy, dtype=float)
    return run_mask(points, heading, int(node), float(reach_m), PLACE_TURN_RAD)


def step_headings(xy: np.ndarray) -> np.ndarray:
    """The direction (n - 1,) of every step of the path ``xy (n, 2)``: node k -> k + 1."""
    steps = np.diff(np.asarray(xy, dtype=float), axis=0)
    return np.arctan2(steps[:, 1], steps[:, 0])


def reference_path_run(xy: np.ndarray, node: int, reach_m: float = PLACE_REACH_M) -> np.ndarray:
    """``path_run`` step by step: the reference it is tested by (and any node index)."""
    place = np.zeros(len(xy), dtype=bool)
    place[node] = True
    steps = np.diff(xy, axis=0)
    heading = np.arctan2(steps[:, 1], steps[:, 0])  # heading[k]: node k -> k + 1
    if len(steps) == 0:
        return place
    reference = heading[max(node - 1, 0)]  # how the robot came in (fixed as the map grows)
    for direction in (1, -1):
        k = node
        while 0 <= k + direction < len(xy):
            step = heading[min(k, k + direction)]
            turn = abs((step - reference + np.pi) % (2 * np.pi) - np.pi)
            far = np.hypot(*(xy[k + direction] - xy[node])) > reach_m
            if turn > PLACE_TURN_RAD or far:
                break
            k += direction
            place[k] = True
    return place


def lane(
    xy: np.ndarray,
    node: int,
    reach_m: float = PLACE_REACH_M,
    half_width_m: float = LANE_HALF_WIDTH_M,
    run: np.ndarray | None = None,
) -> np.ndarray:
    """The run through ``node`` (``path_run``; ``run`` when the caller has it already) and
    every node (n,) bool within ``half_width_m`` of its axis and ``reach_m`` of the node:
    the hallway the node lies in, whichever visit put a node there (a side trip into a room
    ends a run, not the hallway). Compiled: ``place_kernels.lane_mask``."""
    run = path_run(xy, node, reach_m) if run is None else run
    points = np.ascontiguousarray(xy, dtype=float)
    mask = np.ascontiguousarray(run, dtype=bool)
    return lane_mask(points, int(node) % len(points), mask, float(reach_m), float(half_width_m))


def within(xy: np.ndarray, of: np.ndarray, radius_m: float) -> np.ndarray:
    """Nodes (n,) bool within ``radius_m`` of any node in the mask ``of (n,)``."""
    if not of.any():
        return np.zeros(len(xy), dtype=bool)
    points = np.ascontiguousarray(xy, dtype=float)
    return any_within(points, np.ascontiguousarray(points[of]), float(radius_m))


def way_ahead(xy: np.ndarray, node: int, heading_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """The way a robot at ``node`` facing ``heading_rad`` sees ahead: every node's distance
    along the heading ``along_m (n,)``, and the nodes (n,) bool of the way, those in a band
    along the line of sight (``WAY_*``) from the robot up to the first gap along it."""
    along, _, way = way_band(xy, node, heading_rad)
    return along, way


def way_band(
    xy: np.ndarray, node: int, heading_rad: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``way_ahead``'s ``(along_m, lateral_m, way)`` (n,) each, ``lateral_m`` every node's
    distance from the line the robot faces."""
    heading = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    offset = xy - xy[node]
    along = offset @ heading
    lateral = np.abs(offset[:, 0] * heading[1] - offset[:, 1] * heading[0])
    band = (along >= 0.0) & (lateral <= WAY_HALF_WIDTH_M + WAY_SPREAD * along)
    ahead = np.sort(along[band])
    cut = np.flatnonzero(np.diff(np.concatenate([[0.0], ahead])) > WAY_GAP_M)
    reach = ahead[cut[0] - 1] if len(cut) and cut[0] > 0 else (0.0 if len(cut) else math.inf)
    return along, lateral, band & (along <= reach)
