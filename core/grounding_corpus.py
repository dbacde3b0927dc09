"""Training corpus for the grounding model: positive and negative groundings from worlds.

Worlds are the simulated sample tours (``sample_tours/sources/*/world.json`` with their
``route.json``). Each world's topology is the one the engine builds: nodes every 2 m along
the route (the sample route's waypoints, densified), temporal edges between consecutive
nodes, plus revisit edges between nodes within 2.5 m whose segment is free. Every node gets
its ground-truth region; the robot's heading is the route's direction of travel.

An example is (robot node r, heading θ, landmark region L, landmark node l ∈ L, figure node
f, label), featurized by ``core.grounding_features``. l is drawn as the engine weighs
landmark candidates, nearer r likelier (``LANDMARK_SCALE_M``), and never f itself, so a
figure still inside L (up to two negatives per group) is told apart from one past it. Labels
are region-level geometric definitions on the shortest path P from r to f ("after" = path
length of P after its last node in L, "inside" = length of P within L, c_L = mean of L's
nodes, d_L(x) = straight-line distance from x to L's nearest node):

- down: L a hallway, P enters L within 4 m of r, runs ≥ 6 m inside it and reaches f
  within 6 m after leaving it, ahead of the robot (cos(θ, exit − r) > 0.3).
  Negative: P misses L, or after > 10 m, or inside < 3 m, or the exit is behind.
- through: r ∉ L, or r ∈ L ≥ 2 m from c_L ("across the lobby" said in it); P passes
  through L and f lies within 8 m after it (negative: P misses L or after > 14 m).
- across: as through, and f on the opposite side: cos(r − c_L, f − c_L) < −0.5, and when
  r ∈ L also ahead of the robot, cos(θ, f − r) > 0.5 (negative: P misses L, after > 14 m,
  or either cos on the wrong side of 0).
- past: r as for through, P passes through L, 2 m ≤ after ≤ 15 m (negative: misses L or
  > 22 m).
- beyond: f in the 90° cone behind c_L as seen from r, 3 m past it and ≤ 20 m from L
  (negative: f not past c_L along r → c_L).
- near: d_L(f) ≤ 5 m (negative ≥ 10 m); next to: d_L(f) ≤ 3 m and graph distance ≤ 4 m
  (negative ≥ 6 m).
- away from: P avoids L, graph distance from L grows by ≥ 6 m and d_L by ≥ 3 m from r to f
  (negative: f closer to L than r, or P enters L).
- at the end of: L a hallway with r within 6 m of it; its end e is L's node farthest
  along the graph from r (ahead of the robot, ≥ 8 m away); f within 5 m of e and not
  before it (negative: ≥ 9 m from e).

Nodes in the gap between positive and negative are left out. Every (r, relation, L) gives
up to 4 positives and as many negatives (up to two of them nodes of L itself).
The guides' allocentric narration entries (``narration*.json``) add human positives:
figure-region nodes for a landmark-region node, robot at the waypoint where it was said,
with as many negatives from nodes ≥ 6 m from the figure region. Held out: one whole world
(``offices`` by default), so held-out accuracy measures transfer to an unseen building.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.grounding import LANDMARK_SCALE_M, RELATIONS, canonical_relation
from core.grounding_features import (
    GroundingGraph,
    ShortestPathTree,
    batch_features,
    shortest_path_tree,
)
from core.recipes import NarrationSpec, RouteSpec, WorldSpec, load_spec
from core.sample_tours import sample_tours_dir
from core.simulation.world import World, point_in_polygon, world_from_spec

NODE_SPACING_M = 2.0
REVISIT_RADIUS_M = 2.5
HELD_OUT_WORLD = "offices"
ROBOT_NODES_PER_WORLD = 40
LANDMARKS_PER_RELATION = 3
PAIRS_PER_GROUP = 4
_HALLWAY_WORDS = ("hall", "corridor")


@dataclass(frozen=True)
class TourWorld:
    """A world's route topology: ``graph``, ``region (n,)`` index into ``regions`` or -1."""

    name: str
    graph: GroundingGraph
    region: np.ndarray
    regions: tuple  # core.tour_format.Region
    waypoint_node: tuple[int, ...]

    def nodes_of(self, region_id: str) -> np.ndarray:
        ids = [r.id for r in self.regions]
        return np.flatnonzero(self.region == ids.index(region_id)) if region_id in ids \
            else np.array([], dtype=int)


@dataclass(frozen=True)
class Examples:
    """Featurized examples, row-aligned: ``features (m, F)``, ``label (m,)`` bool, ..."""

    relation: np.ndarray
    features: np.ndarray
    label: np.ndarray
    figure_landmark_m: np.ndarray
    human: np.ndarray
    world: np.ndarray

    def __len__(self) -> int:
        return len(self.label)

    def where(self, mask: np.ndarray) -> "Examples":
        return Examples(*(getattr(self, k)[mask] for k in self.__dataclass_fields__))

    @staticmethod
    def concat(parts: list["Examples"]) -> "Examples":
        return Examples(*(np.concatenate([getattr(p, k) for p in parts])
                          for k in Examples.__dataclass_fields__))


@dataclass(frozen=True)
class Corpus:
    train: Examples
    held_out: Examples
    seed: int
    held_out_world: str


def route_graph(world: World, waypoints_m: list[tuple[float, float]]
                ) -> tuple[GroundingGraph, tuple[int, ...]]:
    """Nodes every NODE_SPACING_M along the route, temporal and free revisit edges."""
    points = np.asarray(waypoints_m, dtype=float)
    seg = np.hypot(*np.diff(points, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.arange(0.0, arc[-1] + 1e-9, NODE_SPACING_M)
    xy = np.stack([np.interp(s, arc, points[:, 0]), np.interp(s, arc, points[:, 1])], axis=1)
    step = np.diff(xy, axis=0)
    heading = np.arctan2(step[:, 1], step[:, 0])
    heading = np.concatenate([heading, heading[-1:]])
    edges = [(i, i + 1) for i in range(len(xy) - 1)]
    gaps = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    for i, j in zip(*np.nonzero(np.triu(gaps <= REVISIT_RADIUS_M, k=2))):
        t = np.linspace(0.0, 1.0, 26)[:, None]
        line = xy[i] * (1 - t) + xy[j] * t
        if np.all(world.free_mask(line[:, 0], line[:, 1])):
            edges.append((int(i), int(j)))
    waypoint_node = tuple(int(round(a / NODE_SPACING_M)) for a in arc)
    return GroundingGraph(xy, tuple(edges), heading), waypoint_node


def load_tour_worlds(sources: Path | None = None, only: set[str] | None = None
                     ) -> list[tuple[TourWorld, list]]:
    """Every simulated sample tour world (or those named in ``only``) with its allocentric
    narration entries."""
    sources = sources or sample_tours_dir() / "sources"
    result = []
    for world_path in sorted(sources.glob("*/world.json")):
        folder = world_path.parent
        if not (folder / "route.json").exists() or (only and folder.name not in only):
            continue
        world = world_from_spec(load_spec(world_path, WorldSpec), folder)
        route = load_spec(folder / "route.json", RouteSpec)
        graph, waypoint_node = route_graph(world, route.waypoints)
        region = np.array([next((k for k, r in enumerate(world.regions)
                                 if point_in_polygon(tuple(p), r.polygon)), -1)
                           for p in graph.xy_m])
        entries = [e for n in sorted(folder.glob("narration*.json"))
                   for e in load_spec(n, NarrationSpec).entries
                   if e.meaning is not None and e.meaning.kind == "allocentric"
                   and e.at_waypoint is not None]
        result.append((TourWorld(folder.name, graph, region, world.regions, waypoint_node),
                       entries))
    return result


def _multi_source_dist(graph: GroundingGraph, sources: np.ndarray) -> np.ndarray:
    """Graph distance (n,) from the nearest of ``sources``."""
    dist = np.full(graph.n_nodes, math.inf)
    heap = [(0.0, int(s)) for s in sources]
    dist[sources] = 0.0
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        for v, length, _ in graph.neighbours[u]:
            if d + length < dist[v]:
                dist[v] = d + length
                heapq.heappush(heap, (d + length, v))
    return dist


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


def relation_labels(relation: str, tw: TourWorld, r: int, heading_rad: float,
                    landmark_nodes: np.ndarray, hallway: bool,
                    robot_tree: ShortestPathTree) -> np.ndarray:
    """Label (n,) per figure node: 1 positive, 0 negative, -1 left out (module docstring)."""
    xy, n = tw.graph.xy_m, tw.graph.n_nodes
    in_l = np.zeros(n, dtype=bool)
    in_l[landmark_nodes] = True
    d_r = robot_tree.dist_m
    enter, leave, last = _path_through(robot_tree, in_l)
    passes = np.isfinite(enter)
    with np.errstate(invalid="ignore"):
        after, inside = d_r - leave, leave - enter
    c_l = xy[landmark_nodes].mean(axis=0)
    d_eu = np.min(np.hypot(*(xy[:, None, :] - xy[None, landmark_nodes, :]).transpose(2, 0, 1)),
                  axis=1)
    u_head = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    labels = np.full(n, -1)

    def put(positive: np.ndarray, negative: np.ndarray) -> None:
        labels[negative] = 0
        labels[positive & ~negative] = 1

    if relation == "down" and hallway and enter[landmark_nodes].min() <= 4.0:
        ahead = np.array([(xy[k] - xy[r]) @ u_head / max(np.hypot(*(xy[k] - xy[r])), 1e-9)
                          if k >= 0 else -1.0 for k in last])
        put(passes & (inside >= 6) & (after <= 6) & (ahead > 0.3),
            ~passes | (after > 10) | (inside < 3) | (ahead < 0))
    elif relation in ("through", "across", "past") and (
            not in_l[r] or np.hypot(*(xy[r] - c_l)) >= 2.0):
        side = _cos(xy[r] - c_l, xy - c_l)
        if in_l[r]:  # said inside L: the far side is the one the robot faces
            side = np.maximum(side, -_cos(u_head, xy - xy[r]))
        if relation == "through":
            put(passes & (after <= 8), ~passes | (after > 14))
        elif relation == "across":
            put(passes & (after <= 8) & (side < -0.5), ~passes | (after > 14) | (side > 0))
        else:
            put(passes & (after >= 2) & (after <= 15), ~passes | (after > 22))
    elif relation == "beyond" and np.hypot(*(c_l - xy[r])) >= 3.0:
        u = (c_l - xy[r]) / np.hypot(*(c_l - xy[r]))
        along = (xy - c_l) @ u
        lateral = np.abs((xy - c_l) @ np.array([-u[1], u[0]]))
        put((along >= 3) & (lateral <= along) & (d_eu <= 20), along < 0)
    elif relation == "near":
        put(d_eu <= 5, d_eu >= 10)
    elif relation == "next to":
        put((d_eu <= 3) & (_multi_source_dist(tw.graph, landmark_nodes) <= 4), d_eu >= 6)
    elif relation == "away from":
        d_l = _multi_source_dist(tw.graph, landmark_nodes)
        if d_l[r] <= 20:
            put(~passes & (d_l >= d_l[r] + 6) & (d_eu >= d_eu[r] + 3), (d_l <= d_l[r]) | passes)
    elif relation == "at the end of" and hallway and d_eu[r] <= 6:
        end = landmark_nodes[np.argmax(np.where(np.isfinite(d_r[landmark_nodes]),
                                                d_r[landmark_nodes], -1))]
        if d_r[end] >= 8 and (xy[end] - xy[r]) @ u_head > 0:
            d_e = shortest_path_tree(tw.graph, int(end)).dist_m
            put((d_e <= 5) & (d_r >= d_r[end] - 0.5), d_e >= 9)
    labels[in_l] = 0 if np.any((labels == 1) & ~in_l) else -1
    labels[r] = -1
    return labels


def _cos(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """cos of the angle between vector a (2,) and each row of b (m, 2)."""
    return (b @ a) / np.maximum(np.hypot(*a) * np.hypot(b[:, 0], b[:, 1]), 1e-9)


class _Featurizer:
    """Feature rows for (robot, landmark) pairs of one world, trees cached per source node."""

    def __init__(self, tw: TourWorld) -> None:
        self.tw, self.trees = tw, {}

    def tree(self, node: int) -> ShortestPathTree:
        if node not in self.trees:
            self.trees[node] = shortest_path_tree(self.tw.graph, node)
        return self.trees[node]

    def rows(self, r: int, heading_rad: float, l: int) -> np.ndarray:
        return batch_features(self.tw.graph, r, heading_rad, self.tree(l), self.tree(r).dist_m)


def _group(feat: _Featurizer, rng: np.random.Generator, relation: str, r: int,
           heading: float, landmark_nodes: np.ndarray, positives: np.ndarray,
           negatives: np.ndarray, human: bool, k: int = PAIRS_PER_GROUP) -> list[tuple]:
    """Up to k positive and as many negative (relation, features, label, ...) rows."""
    k = min(k, len(positives), len(negatives))
    rows = []
    xy = feat.tw.graph.xy_m
    for figures, label in ((rng.choice(positives, k, replace=False), True),
                           (_hard_first(xy, landmark_nodes, negatives, k, rng), False)):
        for f in figures:
            l = _landmark_node(xy, r, landmark_nodes[landmark_nodes != f], rng)
            l = int(f) if l is None else l  # a one-node region: "the figure is not the landmark"
            x = feat.rows(r, heading, l)[f]
            rows.append((relation, x, label, float(np.hypot(*(xy[f] - xy[l]))), human,
                         feat.tw.name))
    return rows


def _landmark_node(xy: np.ndarray, r: int, nodes: np.ndarray, rng: np.random.Generator
                   ) -> int | None:
    """A node of the landmark region as the engine would pick it: nearer the robot likelier
    (``LANDMARK_SCALE_M``); None if the region has no node left."""
    if len(nodes) == 0:
        return None
    weight = np.exp(-np.hypot(*(xy[nodes] - xy[r]).T) / LANDMARK_SCALE_M)
    return int(rng.choice(nodes, p=weight / weight.sum()))


def _hard_first(xy: np.ndarray, landmark_nodes: np.ndarray, negatives: np.ndarray, k: int,
                rng: np.random.Generator) -> np.ndarray:
    """k negatives, half of them from the third nearest to the landmark (hard negatives)."""
    gap = np.min(np.hypot(*(xy[negatives, None, :] - xy[None, landmark_nodes, :])
                          .transpose(2, 0, 1)), axis=1)
    near = negatives[np.argsort(gap, kind="stable")[: max(1, len(negatives) // 3)]]
    hard = rng.choice(near, min(k // 2, len(near)), replace=False)
    rest = np.setdiff1d(negatives, hard)
    return np.concatenate([hard, rng.choice(rest, k - len(hard), replace=False)]).astype(int)


def _negatives(labels: np.ndarray, in_l: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Negative figures, at most two of them a node of the landmark region."""
    outside = np.flatnonzero((labels == 0) & ~in_l)
    inside = np.flatnonzero((labels == 0) & in_l)
    return np.concatenate([outside, rng.choice(inside, min(2, len(inside)), replace=False)])


def geometric_examples(tw: TourWorld, rng: np.random.Generator) -> list[tuple]:
    """Examples from the geometric relation definitions at random robot nodes."""
    feat, rows = _Featurizer(tw), []
    region_ids = [k for k in range(len(tw.regions)) if np.any(tw.region == k)]
    robots = rng.choice(tw.graph.n_nodes, min(ROBOT_NODES_PER_WORLD, tw.graph.n_nodes),
                        replace=False)
    for r in map(int, robots):
        heading, robot_tree = float(tw.graph.heading_rad[r]), feat.tree(r)
        for relation in RELATIONS:
            groups = 0
            # the region the robot stands in first: guides often name it (and the engine
            # tries it whether or not it was labelled)
            own = [k for k in region_ids if k == tw.region[r]]
            for k in own + [k for k in rng.permutation(region_ids) if k not in own]:
                nodes = np.flatnonzero(tw.region == k)
                hallway = any(w in tw.regions[k].type for w in _HALLWAY_WORDS)
                labels = relation_labels(relation, tw, r, heading, nodes, hallway, robot_tree)
                in_l = tw.region == k
                positives = np.flatnonzero(labels == 1)
                if len(positives) == 0:
                    continue
                rows += _group(feat, rng, relation, r, heading, nodes, positives,
                               _negatives(labels, in_l, rng), human=False)
                groups += 1
                if groups == LANDMARKS_PER_RELATION:
                    break
    return rows


def human_examples(tw: TourWorld, entries: list, rng: np.random.Generator) -> list[tuple]:
    """Examples from the guides' allocentric narration (figure region nodes are positive)."""
    feat, rows = _Featurizer(tw), []
    xy = tw.graph.xy_m
    for entry in entries:
        meaning = entry.meaning
        figure, landmark = tw.nodes_of(meaning.figure_region), \
            tw.nodes_of(meaning.landmark_region)
        if len(figure) == 0 or len(landmark) == 0:
            continue
        r = min(tw.waypoint_node[entry.at_waypoint], tw.graph.n_nodes - 1)
        gap = np.min(np.hypot(*(xy[:, None, :] - xy[None, figure, :]).transpose(2, 0, 1)),
                     axis=1)
        far = np.flatnonzero((gap >= 6.0) & ~np.isin(np.arange(len(xy)), landmark))
        rows += _group(feat, rng, canonical_relation(meaning.relation), r,
                       float(tw.graph.heading_rad[r]), landmark, figure[figure != r], far,
                       human=True, k=6)
    return rows


def _as_examples(rows: list[tuple]) -> Examples:
    relation, x, label, d, human, world = zip(*rows)
    return Examples(np.array(relation), np.stack(x), np.array(label, dtype=bool),
                    np.array(d), np.array(human, dtype=bool), np.array(world))


def build_corpus(seed: int = 0, held_out_world: str = HELD_OUT_WORLD,
                 sources: Path | None = None, only: set[str] | None = None) -> Corpus:
    """Seeded corpus over the sample tour worlds (or ``only`` those); ``held_out_world`` is
    kept for testing."""
    rng = np.random.default_rng(seed)
    rows = []
    for tw, entries in load_tour_worlds(sources, only):
        rows += geometric_examples(tw, rng) + human_examples(tw, entries, rng)
    examples = _as_examples(rows)
    held = examples.world == held_out_world
    return Corpus(examples.where(~held), examples.where(held), seed, held_out_world)
