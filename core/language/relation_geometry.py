"""Geometric definitions of the spatial relations, the labels of the grounding corpus.

For a robot node r with heading θ, a landmark region L (its nodes) and every figure node f
of a route topology, ``relation_labels`` says whether "f is <relation> L", said at r, is
true (1), false (0) or too close to call (-1, left out). The definitions are region-level,
on the shortest path P from r to f ("after" = path length of P after its last node in L,
"inside" = length of P within L, c_L = mean of L's nodes, d_L(x) = straight-line distance
from x to L's nearest node):

- down: L a hallway, P enters L within 4 m of r, runs ≥ 6 m inside it and reaches f
  within 6 m after leaving it, ahead of the robot (cos(θ, exit − r) > 0.3).
  Negative: P misses L, or after > 10 m, or inside < 3 m, or the exit is behind.
- through: r ∉ L, or r ∈ L ≥ 2 m from c_L ("across the lobby" said in it); P passes
  through L and f lies within 8 m after it (negative: P misses L, after > 14 m, or f on
  the robot's side of L, cos(r − c_L, f − c_L) > 0.5; said inside L: behind the robot,
  cos(θ, f − r) < −0.5).
- across: as through, and f on the opposite side: cos(r − c_L, f − c_L) < −0.5, and when
  r ∈ L also ahead of the robot, cos(θ, f − r) > 0.5 (negative: P misses L, after > 14 m,
  or either cos on the wrong side of 0).
- past: r as for through, P passes through L, 2 m ≤ after ≤ 15 m (negative: misses L,
  > 22 m, or f on the robot's side of L, as for through).
- beyond: f in the 90° cone behind c_L as seen from r, 3 m past it and ≤ 20 m from L
  (negative: f not past c_L along r → c_L).
- near: d_L(f) ≤ 5 m (negative ≥ 10 m); next to: d_L(f) ≤ 3 m and graph distance ≤ 4 m
  (negative ≥ 6 m).
- away from: P avoids L, graph distance from L grows by ≥ 6 m and d_L by ≥ 3 m from r to f
  (negative: f closer to L than r, or P enters L).
- at the end of: L a hallway with r within 6 m of it; its end e is L's node farthest
  along the way the robot faces (``way_ahead``: the hallway's far end, ≥ 8 m ahead,
  however the hallway connects elsewhere); f within 5 m of e and not before it
  (negative: ≥ 9 m from e).

Nodes in the gap between positive and negative are left out; nodes of L are negatives
when some node outside L is positive.
"""

from __future__ import annotations

import math

import numpy as np

from core.language.graph_kernels import multi_source_dist
from core.language.grounding_graph import (
    GroundingGraph,
    ShortestPathTree,
    shortest_path_tree,
    way_ahead,
)

# Straight-line distance from the landmark at which a figure is surely not "near" / "next
# to" it: the definitions' negatives (the engine also vetoes such figures).
TOO_FAR_M = {"near": 10.0, "next to": 6.0}


def _multi_source_dist(graph: GroundingGraph, sources: np.ndarray) -> np.ndarray:
    """Graph distance (n,) from the nearest of ``sources`` (compiled:
    ``graph_kernels.multi_source_dist``)."""
    indptr, target, length, _ = graph.csr
    return multi_source_dist(indptr, target, length, np.asarray(sources, dtype=np.int64))


def _path_through(tree: ShortestPathTree, in_l: np.ndarray) -> tuple[np.ndarray, ...]:
    """Per node f: distance at which the robot's path to f first/last is in L (inf if never),
    and the last L node on it (-1)."""
    n = len(in_l)
    enter, leave, last = np.full(n, math.inf), np.full(n, math.inf), np.full(n, -1)
    for f in np.argsort(tree.dist_m):
        if not np.isfinite(tree.dist_m[f]):
            break
        p = tree.prev[f]
        if p >= 0:
            enter[f], leave[f], last[f] = enter[p], leave[p], last[p]
        if in_l[f]:
            enter[f] = min(enter[f], tree.dist_m[f])
            leave[f], last[f] = tree.dist_m[f], f
    return enter, leave, last


def relation_labels(
    relation: str,
    graph: GroundingGraph,
    r: int,
    heading_rad: float,
    landmark_nodes: np.ndarray,
    hallway: bool,
    robot_tree: ShortestPathTree,
) -> np.ndarray:
    """Label (n,) per figure node: 1 positive, 0 negative, -1 left out (module docstring)."""
    xy, n = graph.xy_m, graph.n_nodes
    in_l = np.zeros(n, dtype=bool)
    in_l[landmark_nodes] = True
    d_r = robot_tree.dist_m
    enter, leave, last = _path_through(robot_tree, in_l)
    passes = np.isfinite(enter)
    with np.errstate(invalid="ignore"):
        after, inside = d_r - leave, leave - enter
    c_l = xy[landmark_nodes].mean(axis=0)
    d_eu = np.min(
        np.hypot(*(xy[:, None, :] - xy[None, landmark_nodes, :]).transpose(2, 0, 1)), axis=1
    )
    u_head = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    labels = np.full(n, -1)

    def put(positive: np.ndarray, negative: np.ndarray) -> None:
        labels[negative] = 0
        labels[positive & ~negative] = 1

    if relation == "down" and hallway and enter[landmark_nodes].min() <= 4.0:
        ahead = np.array(
            [
                (xy[k] - xy[r]) @ u_head / max(np.hypot(*(xy[k] - xy[r])), 1e-9) if k >= 0 else -1.0
                for k in last
            ]
        )
        put(
            passes & (inside >= 6) & (after <= 6) & (ahead > 0.3),
            ~passes | (after > 10) | (inside < 3) | (ahead < 0),
        )
    elif relation in ("through", "across", "past") and (
        not in_l[r] or np.hypot(*(xy[r] - c_l)) >= 2.0
    ):
        side = _cos(xy[r] - c_l, xy - c_l)
        if in_l[r]:  # said inside L: the far side is the one the robot faces
            side = np.maximum(side, -_cos(u_head, xy - xy[r]))
        # through and past: the figure is beyond the landmark, never back on the robot's side
        # of it (said inside L, where either side may be ahead: behind the robot)
        if in_l[r]:
            behind = _cos(u_head, xy - xy[r]) < -0.5
        else:
            behind = _cos(xy[r] - c_l, xy - c_l) > 0.5
        if relation == "through":
            put(passes & (after <= 8), ~passes | (after > 14) | behind)
        elif relation == "across":
            put(passes & (after <= 8) & (side < -0.5), ~passes | (after > 14) | (side > 0))
        else:
            put(passes & (after >= 2) & (after <= 15), ~passes | (after > 22) | behind)
    elif relation == "beyond" and np.hypot(*(c_l - xy[r])) >= 3.0:
        u = (c_l - xy[r]) / np.hypot(*(c_l - xy[r]))
        along = (xy - c_l) @ u
        lateral = np.abs((xy - c_l) @ np.array([-u[1], u[0]]))
        put((along >= 3) & (lateral <= along) & (d_eu <= 20), along < 0)
    elif relation == "near":
        put(d_eu <= 5, d_eu >= TOO_FAR_M["near"])
    elif relation == "next to":
        too_far = d_eu >= TOO_FAR_M["next to"]
        put((d_eu <= 3) & (_multi_source_dist(graph, landmark_nodes) <= 4), too_far)
    elif relation == "away from":
        d_l = _multi_source_dist(graph, landmark_nodes)
        if d_l[r] <= 20:
            put(~passes & (d_l >= d_l[r] + 6) & (d_eu >= d_eu[r] + 3), (d_l <= d_l[r]) | passes)
    elif relation == "at the end of" and hallway and d_eu[r] <= 6:
        along, way = way_ahead(xy, r, heading_rad)
        ends = np.flatnonzero(way & in_l & np.isfinite(d_r))
        end = ends[np.argmax(along[ends])] if len(ends) else r
        if along[end] >= 8:
            d_e = shortest_path_tree(graph, int(end)).dist_m
            put((d_e <= 5) & (d_r >= d_r[end] - 0.5), d_e >= 9)
    labels[in_l] = 0 if np.any((labels == 1) & ~in_l) else -1
    labels[r] = -1
    return labels


def _cos(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """cos of the angle between vector a (2,) and each row of b (m, 2)."""
    return (b @ a) / np.maximum(np.hypot(*a) * np.hypot(b[:, 0], b[:, 1]), 1e-9)
