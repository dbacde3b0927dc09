"""Where an allocentric description's figure may be: places in the map, and one not yet in it.

``figure_places`` is the rule over the map's nodes: the figure is a place named so (an
instance: ``NAMED_PLACE_M`` around a node that heard the figure's label) or a new place
(first reached after the words, away from every place reached before them), never a place
named otherwise; and for relations that point ahead (``AHEAD``), not the run of the path the
robot came through into the one the words were said in.

``with_frontier`` adds the explicit hypothesis that the figure is a place the map does not
hold yet: one virtual node a step ahead of the newest node, along its heading, joined to it
by an edge. The grounding model scores it like any other node (a leaf does not change the
other nodes' shortest paths, so their scores are unchanged), and while it fits the words
better than every node in the map, a description waits in the queue instead of landing on
what exists (``core.mapping.allocentric``).

A named place the map holds but its paths do not reach yet (the robot came round a block
towards it, and the loop is not closed) is not a place not yet in the map, but the way
ahead may lead to it: ``via_frontier`` joins a copy of it to the frontier, so the model
scores it along the way the robot faces as well (a leaf again: the other nodes' scores are
unchanged), and ``fold_copies`` gives it the better of its two scores.

``place_posterior`` turns figure likelihoods into the belief that each node lies in the
figure's place; ``label_probabilities`` are the figure priors of every node and the frontier;
``next_run`` is the hallway the path turns into after the one the words were said in (a
landmark candidate for a repeated description).
"""

from __future__ import annotations

import numpy as np

from core.language.grounding import canonical_relation
from core.language.grounding_graph import GroundingGraph, path_run, way_ahead, within
from core.language.lexicon import RELATIONS
from core.mapping.labels import NodeLabels

# A label names the place around the node that heard it: the nodes within this (half a
# room; the evaluation counts nodes this close as one place, REVISIT_RADIUS_M).
NAMED_PLACE_M = 3.0
# Relations whose figure lies ahead, past or through the landmark, not behind the robot.
AHEAD = frozenset(RELATIONS) - {"near", "next to"}
MIN_FRONTIER_STEP_M = 1.0  # the virtual node is at least this far ahead of the newest
# "At the end of": a figure this far or more before the far end of the way ahead is surely
# not at it (``relation_geometry``'s definition: negatives ≥ 9 m from the end).
SHORT_OF_THE_END_M = 9.0


def with_frontier(
    poses: np.ndarray, edges: tuple[tuple[int, int], ...]
) -> tuple[np.ndarray, tuple[tuple[int, int], ...]]:
    """Poses (n + 1, 3) and edges with the frontier node (index n) one step ahead of node
    n - 1: as far as that node's last step (the map's node spacing), along its heading."""
    n = len(poses)
    if n == 0:
        return poses, edges
    last = poses[n - 1]
    step = np.hypot(*(last[:2] - poses[n - 2, :2])) if n >= 2 else MIN_FRONTIER_STEP_M
    step = max(float(step), MIN_FRONTIER_STEP_M)
    ahead = last[:2] + step * np.array([np.cos(last[2]), np.sin(last[2])])
    extended = np.empty((n + 1, 3))
    extended[:n], extended[n, :2], extended[n, 2] = poses, ahead, last[2]
    return extended, (*edges, (n - 1, n))


def figure_places(
    xy: np.ndarray,
    spoken: np.ndarray,
    named: np.ndarray,
    said: int,
    run: np.ndarray,
    relation: str,
    headings: np.ndarray | None = None,
) -> np.ndarray:
    """The nodes (n,) bool that may be the figure (module text), given the nodes that heard
    a label directly (``spoken``), those that heard the figure's label (``named``), the node
    the words were said at and the run of the path (``run (n,)`` bool) they were said in
    (``headings``: the path's ``step_headings``, when the caller has them)."""
    otherwise = spoken & ~named
    instance = within(xy, named, NAMED_PLACE_M)
    earlier = (np.arange(len(xy)) <= said) & ~instance
    allowed = (instance | ~within(xy, earlier, NAMED_PLACE_M)) & ~(
        within(xy, otherwise, NAMED_PLACE_M) & ~instance
    )
    start = int(np.argmax(run))  # the first node of the run the words were said in
    if canonical_relation(relation) in AHEAD and start > 0:
        came = path_run(xy, start - 1, headings=headings) & (np.arange(len(xy)) < start)
        allowed &= ~within(xy, came, NAMED_PLACE_M)
    return np.asarray(allowed, dtype=bool)


def figure_candidates(
    allowed: np.ndarray, around: slice, close: np.ndarray | None, short: np.ndarray | None
) -> np.ndarray:
    """The nodes (n + 1,) bool left by the allocentric grounder's rules that do not depend
    on the model's scores: ``allowed``, less the nodes ``around`` the words, those not
    ``close`` to a landmark candidate and those ``short`` of the end (each if it applies)."""
    left = allowed.copy()
    left[around] = False
    if close is not None:
        left &= close
    if short is not None:
        left &= ~short
    return left


def place_posterior(xy: np.ndarray, likelihoods: np.ndarray, frontier: float) -> np.ndarray:
    """p(node k lies in the figure's place) (n,) for node positions ``xy (n, 2)``.

    A description names one place. Each node that fits (likelihood > 0) stands for the
    hypothesis "the figure is the place around this node", weighted by its likelihood over
    the number of fitting nodes within ``NAMED_PLACE_M`` (they share one place, so a place
    counts once however many nodes it has), and the frontier (a place not yet in the map) for
    one more; normalized together, that is their posterior. A node lies in the figure's
    place when the figure is the place around it or around a fitting node within
    ``NAMED_PLACE_M`` (clipped at 1). So a room that alone fits has about 1 at each of its
    nodes, while likelihoods spread evenly along a hallway share one place's belief.
    """
    fits = np.flatnonzero(likelihoods > 0)
    if not len(fits):
        return np.zeros(len(likelihoods))
    near = np.linalg.norm(xy[:, None, :] - xy[None, fits, :], axis=2) <= NAMED_PLACE_M
    weight = likelihoods[fits] / near[fits].sum(axis=0)
    posterior = weight / (weight.sum() + max(frontier, 0.0))
    return np.minimum(near.astype(float) @ posterior, 1.0)


def next_run(
    xy: np.ndarray, run: np.ndarray, in_reach: np.ndarray, headings: np.ndarray | None = None
) -> np.ndarray:
    """The run of the path (n + 1,) bool the robot turned into after the one the words were
    said in (``run``), as far as it lies ``in_reach`` of where they were said: at a junction
    the guide may name the hallway in view ahead. All false while the map (its last node
    being the frontier) has no node past the run."""
    after = int(np.flatnonzero(run)[-1]) + 1
    ahead = np.zeros(len(xy), dtype=bool)
    if after < len(xy) - 1:
        ahead = path_run(xy, after, headings=headings) & (np.arange(len(xy)) >= after) & in_reach
        ahead[-1] = False
    return ahead


def via_frontier(graph: GroundingGraph, unreached: np.ndarray) -> tuple[GroundingGraph, np.ndarray]:
    """``graph`` (its last node the frontier) with a copy of every node in ``unreached``
    (n,) bool joined to the frontier by one edge, and the nodes (m,) the copies stand for
    (nodes n .. n + m - 1 of the new graph)."""
    originals = np.flatnonzero(unreached)
    if not len(originals):
        return graph, originals
    frontier = graph.n_nodes - 1
    copies = tuple((frontier, graph.n_nodes + k) for k in range(len(originals)))
    heading = None if graph.heading_rad is None else graph.heading_rad[originals]
    return GroundingGraph(
        np.vstack([graph.xy_m, graph.xy_m[originals]]),
        (*graph.edges, *copies),
        None if heading is None else np.concatenate([graph.heading_rad, heading]),
    ), originals


def fold_copies(likelihoods: np.ndarray, originals: np.ndarray) -> np.ndarray:
    """Likelihoods (n + m,) of a ``via_frontier`` graph back to its n nodes: each original
    has the better of its own and its copy's."""
    n = len(likelihoods) - len(originals)
    folded = likelihoods[:n].copy()
    folded[originals] = np.maximum(folded[originals], likelihoods[n:])
    return folded


def heard_by(labels: NodeLabels, figure: int | None) -> tuple[np.ndarray, np.ndarray]:
    """The nodes and the frontier (n + 1,) bool that heard some label directly, and those
    that heard ``figure`` (None: a label never heard); the frontier heard nothing."""
    n = labels.node_count
    spoken, named = np.zeros(n + 1, dtype=bool), np.zeros(n + 1, dtype=bool)
    spoken[:n] = labels.heard()
    if figure is not None:
        named[:n] = labels.heard(figure)
    return spoken, named


def label_probabilities(
    labels: NodeLabels, which: tuple[int | None, ...], size: int
) -> list[np.ndarray]:
    """p(label) (n + 1,) of every node and the frontier (a node with the prior only) under
    its Dirichlet, for each label in ``which`` (the Dirichlets summed once), the vocabulary
    open: a label never heard (None) has the prior's share of a new one, less at nodes
    named something."""
    alphas = labels.alphas(size)
    alphas = np.vstack([alphas, np.full((1, alphas.shape[1]), labels.alpha0)])
    totals = alphas.sum(axis=1)
    return [
        labels.alpha0 / (totals + labels.alpha0) if label is None else alphas[:, label] / totals
        for label in which
    ]


def short_of_the_end(xy: np.ndarray, said: int, heading_rad: float) -> np.ndarray:
    """The nodes (n,) bool surely not "at the end of" the hallway the guide faced: on the way
    ahead of node ``said`` along ``heading_rad`` (``way_ahead``, as far as the map shows it)
    and ``SHORT_OF_THE_END_M`` or more before its far end. A room off to the side is not on
    the way, and the end moves on as the map grows along it."""
    along, way = way_ahead(xy, said, heading_rad)
    if not way.any():
        return way
    return way & (along <= along[way].max() - SHORT_OF_THE_END_M)
