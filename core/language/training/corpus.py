"""Training corpus for the grounding model: positive and negative groundings from worlds.

The worlds and their route topologies come from ``core.language.training.worlds``.

An example is (robot node r, heading θ, landmark region L, landmark node l ∈ L, figure node
f, label), featurized by ``core.language.grounding_features``. l is drawn as the engine weighs
landmark candidates, nearer r likelier (``LANDMARK_SCALE_M``), and never f itself, so a
figure still inside L (up to two negatives per group) is told apart from one past it. Labels
are region-level geometric definitions of the relations (``core.language.relation_geometry``).

Every (r, relation, L) gives up to 4 positives and as many negatives (up to two of them
nodes of L itself).
The guides' allocentric narration entries (``narration*.json``) add human positives:
figure-region nodes for a landmark-region node, robot at the waypoint where it was said,
with as many negatives from nodes ≥ 6 m from the figure region. Held out: one whole world
(``offices`` by default), so held-out accuracy measures transfer to an unseen building.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.language.grounding import LANDMARK_SCALE_M, RELATIONS, canonical_relation
from core.language.grounding_features import batch_features
from core.language.grounding_graph import ShortestPathTree, shortest_path_tree
from core.language.relation_geometry import relation_labels
from core.language.training.worlds import TourWorld, load_tour_worlds
from core.tours.recipes import NarrationEntry

HELD_OUT_WORLD = "offices"
ROBOT_NODES_PER_WORLD = 80
END_ROBOT_NODES_PER_WORLD = 120
LANDMARKS_PER_RELATION = 3
PAIRS_PER_GROUP = 4
# Relations whose figure lies past the landmark's extent: its own far nodes are the
# negatives that teach them ("end", "other side", "beyond")
PAST_EXTENT = frozenset({"at the end of", "across", "beyond", "past"})
_HALLWAY_WORDS = ("hall", "corridor")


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

    def where(self, mask: np.ndarray) -> Examples:
        return Examples(*(getattr(self, k)[mask] for k in self.__dataclass_fields__))

    @staticmethod
    def concat(parts: list[Examples]) -> Examples:
        return Examples(
            *(np.concatenate([getattr(p, k) for p in parts]) for k in Examples.__dataclass_fields__)
        )


@dataclass(frozen=True)
class Corpus:
    train: Examples
    held_out: Examples
    seed: int
    held_out_world: str


class _Featurizer:
    """Feature rows for (robot, landmark) pairs of one world, trees cached per source node."""

    def __init__(self, tw: TourWorld) -> None:
        self.tw = tw
        self.trees: dict[int, ShortestPathTree] = {}

    def tree(self, node: int) -> ShortestPathTree:
        if node not in self.trees:
            self.trees[node] = shortest_path_tree(self.tw.graph, node)
        return self.trees[node]

    def rows(self, r: int, heading_rad: float, lm: int) -> np.ndarray:
        return batch_features(self.tw.graph, r, heading_rad, self.tree(lm), self.tree(r).dist_m)


def _group(
    feat: _Featurizer,
    rng: np.random.Generator,
    relation: str,
    r: int,
    heading: float,
    landmark_nodes: np.ndarray,
    positives: np.ndarray,
    negatives: np.ndarray,
    human: bool,
    k: int = PAIRS_PER_GROUP,
) -> list[tuple]:
    """Up to k positive and as many negative (relation, features, label, ...) rows."""
    k = min(k, len(positives), len(negatives))
    rows = []
    xy = feat.tw.graph.xy_m
    for figures, label in (
        (rng.choice(positives, k, replace=False), True),
        (_hard_first(xy, landmark_nodes, negatives, k, rng), False),
    ):
        for f in figures:
            picked = _landmark_node(xy, r, landmark_nodes[landmark_nodes != f], rng)
            # a one-node region: "the figure is not the landmark"
            lm = int(f) if picked is None else picked
            x = feat.rows(r, heading, lm)[f]
            rows.append(
                (relation, x, label, float(np.hypot(*(xy[f] - xy[lm]))), human, feat.tw.name)
            )
    return rows


def _landmark_node(
    xy: np.ndarray, r: int, nodes: np.ndarray, rng: np.random.Generator
) -> int | None:
    """A node of the landmark region as the engine would pick it: nearer the robot likelier
    (``LANDMARK_SCALE_M``); None if the region has no node left."""
    if len(nodes) == 0:
        return None
    weight = np.exp(-np.hypot(*(xy[nodes] - xy[r]).T) / LANDMARK_SCALE_M)
    return int(rng.choice(nodes, p=weight / weight.sum()))


def _hard_first(
    xy: np.ndarray,
    landmark_nodes: np.ndarray,
    negatives: np.ndarray,
    k: int,
    rng: np.random.Generator,
) -> np.ndarray:
    """k negatives, half of them from the third nearest to the landmark (hard negatives)."""
    gap = np.min(
        np.hypot(*(xy[negatives, None, :] - xy[None, landmark_nodes, :]).transpose(2, 0, 1)), axis=1
    )
    near = negatives[np.argsort(gap, kind="stable")[: max(1, len(negatives) // 3)]]
    hard = rng.choice(near, min(k // 2, len(near)), replace=False)
    rest = np.setdiff1d(negatives, hard)
    return np.concatenate([hard, rng.choice(rest, k - len(hard), replace=False)]).astype(int)


def _negatives(
    labels: np.ndarray,
    in_l: np.ndarray,
    rng: np.random.Generator,
    relation: str,
    robot_dist_m: np.ndarray,
) -> np.ndarray:
    """Negative figures, at most two of them a node of the landmark region; for the
    relations whose figure lies past the landmark's extent (``PAST_EXTENT``) up to
    ``PAIRS_PER_GROUP`` of them, the landmark's far part likelier (the figure is beyond the
    hallway's end or the courtyard's far side, not on it)."""
    outside = np.flatnonzero((labels == 0) & ~in_l)
    inside = np.flatnonzero((labels == 0) & in_l & np.isfinite(robot_dist_m))
    if relation not in PAST_EXTENT or len(inside) == 0:
        return np.concatenate([outside, rng.choice(inside, min(2, len(inside)), replace=False)])
    weight = robot_dist_m[inside] + 1.0
    picked = rng.choice(
        inside, min(PAIRS_PER_GROUP, len(inside)), replace=False, p=weight / weight.sum()
    )
    return np.concatenate([outside, picked])


def geometric_examples(tw: TourWorld, rng: np.random.Generator) -> list[tuple]:
    """Examples from the geometric relation definitions at random robot nodes."""
    feat, rows = _Featurizer(tw), []
    region_ids = [k for k in range(len(tw.regions)) if np.any(tw.region == k)]
    robots = rng.choice(
        tw.graph.n_nodes, min(ROBOT_NODES_PER_WORLD, tw.graph.n_nodes), replace=False
    )
    # "at the end of" holds only in a hallway with its end well ahead: more robot nodes
    extra = rng.choice(
        tw.graph.n_nodes, min(END_ROBOT_NODES_PER_WORLD, tw.graph.n_nodes), replace=False
    )
    visits = [(int(r), RELATIONS) for r in robots] + [(int(r), ("at the end of",)) for r in extra]
    for r, relations in visits:
        heading, robot_tree = float(tw.heading_rad[r]), feat.tree(r)
        for relation in relations:
            groups = 0
            # the region the robot stands in first: guides often name it (and the engine
            # tries it whether or not it was labelled)
            own = [k for k in region_ids if k == tw.region[r]]
            for k in own + [k for k in rng.permutation(region_ids) if k not in own]:
                nodes = np.flatnonzero(tw.region == k)
                hallway = any(w in tw.regions[k].type for w in _HALLWAY_WORDS)
                labels = relation_labels(relation, tw.graph, r, heading, nodes, hallway, robot_tree)
                in_l = tw.region == k
                positives = np.flatnonzero(labels == 1)
                if len(positives) == 0:
                    continue
                rows += _group(
                    feat,
                    rng,
                    relation,
                    r,
                    heading,
                    nodes,
                    positives,
                    _negatives(labels, in_l, rng, relation, robot_tree.dist_m),
                    human=False,
                )
                groups += 1
                if groups == LANDMARKS_PER_RELATION:
                    break
    return rows


def human_examples(
    tw: TourWorld, entries: list[NarrationEntry], rng: np.random.Generator
) -> list[tuple]:
    """Examples from the guides' allocentric narration (figure region nodes are positive)."""
    feat, rows = _Featurizer(tw), []
    xy = tw.graph.xy_m
    for entry in entries:
        meaning = entry.meaning
        if meaning is None or meaning.relation is None or meaning.landmark_region is None:
            continue
        if entry.at_waypoint is None:
            continue
        figure, landmark = tw.nodes_of(meaning.figure_region), tw.nodes_of(meaning.landmark_region)
        if len(figure) == 0 or len(landmark) == 0:
            continue
        r = min(tw.waypoint_node[entry.at_waypoint], tw.graph.n_nodes - 1)
        gap = np.min(np.hypot(*(xy[:, None, :] - xy[None, figure, :]).transpose(2, 0, 1)), axis=1)
        far = np.flatnonzero((gap >= 6.0) & ~np.isin(np.arange(len(xy)), landmark))
        rows += _group(
            feat,
            rng,
            canonical_relation(meaning.relation),
            r,
            float(tw.heading_rad[r]),
            landmark,
            figure[figure != r],
            far,
            human=True,
            k=6,
        )
    return rows


def _as_examples(rows: list[tuple]) -> Examples:
    relation, x, label, d, human, world = zip(*rows)
    return Examples(
        np.array(relation),
        np.stack(x),
        np.array(label, dtype=bool),
        np.array(d),
        np.array(human, dtype=bool),
        np.array(world),
    )


def build_corpus(
    seed: int = 0,
    held_out_world: str = HELD_OUT_WORLD,
    sources: Path | None = None,
    only: set[str] | None = None,
) -> Corpus:
    """Seeded corpus over the sample tour worlds (or ``only`` those); ``held_out_world`` is
    kept for testing."""
    rng = np.random.default_rng(seed)
    rows = []
    for tw, entries in load_tour_worlds(sources, only):
        rows += geometric_examples(tw, rng) + human_examples(tw, entries, rng)
    examples = _as_examples(rows)
    held = examples.world == held_out_world
    return Corpus(examples.where(~held), examples.where(held), seed, held_out_world)
