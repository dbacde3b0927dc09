"""Semantic accuracy per true region and per place, the way the paper's Table 3 measures it
(5.8), with its rule for a wrong map.

Table 3 scores "the regions for which language contributed to their label distributions":
the cosine similarity of each one's one-hot true label and its label distribution, averaged
per type. What a region is can be read two ways, and both are measured. Here a true region
is a polygon of the tour's region map and its nodes are the top particle's nodes whose true
position lies in it. Three figures per region type:

- ``region`` (a true region, the reading the project's issue asked for): over the regions
  language contributed to (at least one node with label evidence), the cosine between the
  one-hot true label and the region's label distribution: the mean distribution of its
  nodes language contributed to.
- ``places`` (the paper's own word: its map is "a set of places, regions in the
  environment a fixed distance apart", 3.1, and its fixed segmentation gives "multiple
  regions being used to model the same area", 6): over the nodes language contributed to,
  each node's cosine, a node in a region the map got wrong scoring uniform. Without that
  rule it is the node-level figure (``metrics.semantic_accuracy``).
- ``all_nodes``: over every region the robot visited, the mean cosine over *all* its
  nodes, an unlabelled node scoring as the uniform prior, so a gym the map leaves mostly
  unlabelled counts against it.

A mean over labelled nodes (``region``, ``places``) can fall when a map gains a correct but
weaker label: a loop closure's copy (Δα 0.5) of a label heard 1.0 adds a node less sure
than the one that heard it (per place it falls whenever the copy is less sure than the
region's labelled nodes are on average). ``all_nodes`` rises then: the node scored uniform
before.

The wrong-map rule (paper 5.8): a region the map got significantly wrong scores as a
uniform multinomial over the labels (cosine 1/√K), whatever its labels say. A region is
significantly inaccurate when

- *misplaced*: after the rigid alignment of the whole map onto the truth (the ATE's), the
  median error of its nodes exceeds ``MISPLACED_M`` (3 m, the radius within which the
  metrics count two nodes as one place: farther, the region is drawn over another place,
  and a label there names the wrong part of the map), or
- *duplicated*: a true revisit whose returning nodes lie in it was not closed by any loop
  edge (the map holds two copies of the region; the topology metrics' own test).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, TypedDict

import numpy as np

from core.evaluation.ground_truth import GroundTruth
from core.evaluation.metrics import REVISIT_RADIUS_M, closed, rigid_alignment, true_revisits
from core.mapping.snapshot import ParticleSnapshot

MISPLACED_M = REVISIT_RADIUS_M

Inaccuracy = Literal["misplaced", "duplicated"]


@dataclass(frozen=True)
class RegionScore:
    """One true region the robot visited, as the top particle's map has it."""

    region: str
    type: str
    nodes: int
    labelled: int  # nodes language contributed to
    inaccurate: Inaccuracy | None
    score: float | None  # per region: None when language contributed to none of its nodes
    all_nodes_score: float
    place_scores: tuple[float, ...]  # per labelled node (uniform in a wrong region)


class RegionAccuracy(TypedDict):
    """Per region type, the mean of its regions' scores; and how many regions were wrong."""

    region: dict[str, float]
    places: dict[str, float]
    all_nodes: dict[str, float]
    regions: int
    inaccurate: int
    misplaced: int
    duplicated: int


def region_scores(
    particle: ParticleSnapshot, truth: GroundTruth, vocabulary: tuple[str, ...], min_gap: int
) -> list[RegionScore]:
    """Every visited region's scores, in order of first visit (none without language)."""
    if not vocabulary:
        return []
    uniform = 1.0 / np.sqrt(len(vocabulary))
    distributions = np.array(
        [[node.labels.get(label, 0.0) for label in vocabulary] for node in particle.nodes]
    ).reshape(-1, len(vocabulary))
    labelled = np.array([node.informative for node in particle.nodes], dtype=bool)
    wrong = inaccurate_regions(particle, truth, min_gap)
    members: dict[str, list[int]] = {}
    for k, region in enumerate(truth.node_regions[: len(particle.nodes)]):
        if region is not None:
            members.setdefault(region.id, []).append(k)
    by_id = {region.id: region for region in truth.header.regions}
    scores = []
    for region_id, nodes in members.items():
        region = by_id[region_id]
        true_label = truth.canonical_label(region)
        column = vocabulary.index(true_label) if true_label in vocabulary else None
        mine = np.array(nodes)
        cosines = np.array([_cosine(distributions[k], column) for k in mine])
        spoken = mine[labelled[mine]]
        score = _cosine(distributions[spoken].mean(axis=0), column) if spoken.size else None
        all_nodes = float(np.where(labelled[mine], cosines, uniform).mean())
        places = cosines[labelled[mine]]
        if region_id in wrong:
            score = None if score is None else float(uniform)
            all_nodes = float(uniform)
            places = np.full(places.size, uniform)
        scores.append(
            RegionScore(
                region_id,
                region.type,
                len(nodes),
                int(spoken.size),
                wrong.get(region_id),
                score,
                all_nodes,
                tuple(float(c) for c in places),
            )
        )
    return scores


def region_accuracy(scores: list[RegionScore]) -> RegionAccuracy:
    """Per type, the mean of its regions' scores and all-nodes scores, and of its labelled
    nodes' scores (``places``)."""
    paper: dict[str, list[float]] = {}
    every: dict[str, list[float]] = {}
    places: dict[str, list[float]] = {}
    for s in scores:
        every.setdefault(s.type, []).append(s.all_nodes_score)
        if s.score is not None:
            paper.setdefault(s.type, []).append(s.score)
        if s.place_scores:
            places.setdefault(s.type, []).extend(s.place_scores)
    wrong = [s.inaccurate for s in scores if s.inaccurate is not None]
    return {
        "region": {kind: float(np.mean(v)) for kind, v in sorted(paper.items())},
        "places": {kind: float(np.mean(v)) for kind, v in sorted(places.items())},
        "all_nodes": {kind: float(np.mean(v)) for kind, v in sorted(every.items())},
        "regions": len(scores),
        "inaccurate": len(wrong),
        "misplaced": wrong.count("misplaced"),
        "duplicated": wrong.count("duplicated"),
    }


def inaccurate_regions(
    particle: ParticleSnapshot, truth: GroundTruth, min_gap: int
) -> dict[str, Inaccuracy]:
    """Region id -> why the map has it significantly wrong (see the module docstring)."""
    n = len(particle.nodes)
    regions = truth.node_regions[:n]
    wrong: dict[str, Inaccuracy] = {}
    referenced = truth.referenced[:n]
    if referenced.sum() >= 2:
        estimated = particle.poses()[:n, :2]
        rotation, translation = rigid_alignment(estimated[referenced], truth.node_xy[referenced])
        errors = np.linalg.norm(estimated @ rotation.T + translation - truth.node_xy[:n], axis=1)
        by_region: dict[str, list[float]] = {}
        for k in np.flatnonzero(referenced):
            region = regions[k]
            if region is not None:
                by_region.setdefault(region.id, []).append(float(errors[k]))
        for region_id, values in by_region.items():
            if float(np.median(values)) > MISPLACED_M:
                wrong[region_id] = "misplaced"
    loops = [(e.i, e.j) for e in particle.edges if e.kind != "temporal"]
    for event in true_revisits(truth.node_xy[:n], truth.matchable[:n], min_gap):
        if closed(event, loops, truth.node_xy, min_gap):
            continue
        for later in event.later:
            returning = regions[later]
            if returning is not None:
                wrong.setdefault(returning.id, "duplicated")
    return wrong


def _cosine(distribution: np.ndarray, column: int | None) -> float:
    """Cosine of the one-hot vector at ``column`` with ``distribution`` (0 if no column)."""
    norm = float(np.linalg.norm(distribution))
    if column is None or norm == 0.0:
        return 0.0
    return float(distribution[column] / norm)
