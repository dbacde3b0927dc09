"""Whether a description surely cannot settle at this node, from the nodes that may be its figure.

The allocentric grounder (``core.mapping.allocentric``) scores every node as the figure, keeps
the scores only where its rules leave a node (``figure_places.figure_candidates``), and a
description settles only if the best score reaches the threshold, the frontier's is no better
and none of the newest nodes scores half the best (``AllocentricGrounder._settled``). Most
retries of a waiting description fail that test. ``surely_unsettled`` scores just the nodes
the rules leave (``column_kernels.column_likelihoods``: the same model and trees, up to
rounding) and says True only when the test fails with room to spare (``SLACK``, a million
times that rounding): the full scoring would not settle either, so it is not needed.
Otherwise (or when the compiled pass cannot tell) the grounder scores in full, as before.

The bounds follow the grounder's arithmetic: score v = likelihood × ``unlike``; the figure
factor p(label) / reference, the reference the largest p(label) among the nodes with
v ≥ ``MIN_DELTA`` and the frontier's; then the rule of a named instance, which only clears
nodes other than the best one and the frontier (so the best and the frontier's score stand;
the newest nodes' may not). A newest node counts against settling only where it surely
stands: no node heard the figure's label, or the rule keeps it whichever node may be the
best (``_surely_kept``: each node whose upper bound reaches the largest lower bound).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from core.language.column_kernels import column_likelihoods, way_past
from core.language.grounding import MIN_LANDMARK_P, GroundingModel
from core.language.grounding_graph import (
    WAY_GAP_M,
    WAY_HALF_WIDTH_M,
    WAY_SPREAD,
    GroundingGraph,
    shortest_path_forest,
    shortest_path_tree,
    within,
)
from core.mapping.descriptions import MIN_DELTA, RELATIVE_FLOOR
from core.mapping.figure_places import NAMED_PLACE_M, with_frontier

SLACK = 1e-9  # on each approximate likelihood in [0, 1]; rounding differences are ~1e-15
RELATIVE_SLACK = 1e-12  # on the product and quotient that make a score (a few roundings)


class Settling(NamedTuple):
    """What the settling test needs besides the scores: the threshold, the first of the
    newest ``SETTLE_NODES`` nodes, the map's node count n (the frontier is node n) and
    the nodes (n + 1,) bool that heard the figure's label (the named-instance rule)."""

    threshold: float
    newest: int
    n: int
    named: np.ndarray


def surely_unsettled(
    model: GroundingModel,
    relation: str,
    graph: GroundingGraph,
    said: tuple[int, float],
    p_landmark: np.ndarray,
    copies: np.ndarray,
    left: np.ndarray,
    factors: tuple[np.ndarray, np.ndarray],
    settling: Settling,
) -> bool:
    """True only if the description surely does not settle: ``graph`` is the grounder's
    (n + 1 nodes, the frontier last, then the copies of nodes ``copies``), ``said`` the
    node and heading the words were said at, ``p_landmark`` one per graph node, ``left
    (n + 1,)`` the nodes the rules leave, ``factors`` = (``unlike``, p(figure label))
    (n + 1,) each."""
    threshold, newest, n, named = settling
    if threshold <= 0.0:
        return False  # a best of 0 would settle: the bounds below assume it does not
    nodes = np.flatnonzero(left)
    if not len(nodes):
        return True  # every score is 0, below the threshold
    scores = _likelihoods(model, relation, graph, said, p_landmark, copies, nodes)
    if scores is None:
        return False
    unlike, p_label = factors
    v, labels, mapped = scores * unlike[nodes], p_label[nodes], nodes < n
    surely, maybe = mapped & (v - SLACK >= MIN_DELTA), mapped & (v + SLACK >= MIN_DELTA)
    low = max(p_label[n], labels[surely].max(initial=0.0))
    high = max(p_label[n], labels[maybe].max(initial=0.0))
    upper = (v + SLACK) * labels / low * (1.0 + RELATIVE_SLACK)
    lower = np.maximum(v - SLACK, 0.0) * labels / high * (1.0 - RELATIVE_SLACK)
    best = upper[mapped].max(initial=0.0)
    if best < threshold or lower[~mapped].max(initial=0.0) > best:  # ~mapped: the frontier
        return True
    newest_nodes = mapped & (nodes >= newest)
    if lower[newest_nodes].max(initial=0.0) < RELATIVE_FLOOR * best:
        return False
    if named.any():  # the named-instance rule may clear them: only those surely kept
        xy = np.array(graph.xy_m[: n + 1])  # writable: the kernels' warmed signature
        newest_nodes &= _surely_kept(xy, named, nodes, (lower, upper), mapped)
    return bool(lower[newest_nodes].max(initial=0.0) >= RELATIVE_FLOOR * best)


def _surely_kept(
    xy: np.ndarray,
    named: np.ndarray,
    nodes: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray],
    mapped: np.ndarray,
) -> np.ndarray:
    """Which of ``nodes`` (len(nodes),) bool the named-instance rule surely keeps: those
    within ``NAMED_PLACE_M`` of an instance (a node of ``named (n + 1,)`` that near the
    best), for every node that may be the best (its upper bound at least the largest lower
    bound: the best's score is at least every lower bound); ``xy (n + 1, 2)`` the map's
    nodes and the frontier, ``bounds`` the scores' (lower, upper) of ``nodes``."""
    lower, upper = bounds
    top = lower[mapped].max(initial=0.0)
    if top <= 0.0:  # the best may be a node the rules left out (all scores 0)
        return np.zeros(len(nodes), dtype=bool)
    kept = np.ones(len(nodes), dtype=bool)
    for node in nodes[mapped & (upper >= top)]:
        best = np.zeros(len(xy), dtype=bool)
        best[node] = True
        instance = named & within(xy, best, NAMED_PLACE_M)
        if instance.any():
            kept &= within(xy, instance, NAMED_PLACE_M)[nodes]
    return kept


def _likelihoods(
    model: GroundingModel,
    relation: str,
    graph: GroundingGraph,
    said: tuple[int, float],
    p_landmark: np.ndarray,
    copies: np.ndarray,
    nodes: np.ndarray,
) -> np.ndarray | None:
    """``figure_likelihoods`` of ``nodes`` (each the better of its own and its copy's, as
    ``fold_copies``), up to rounding; None where the compiled pass cannot tell."""
    robot, heading = said
    p_l = p_landmark / p_landmark.sum()
    robot_tree = shortest_path_tree(graph, robot)
    reachable = np.isfinite(robot_tree.dist_m)
    landmarks = np.flatnonzero((p_l >= MIN_LANDMARK_P * p_l.max()) & reachable)
    if not len(landmarks):
        return np.zeros(len(nodes))
    copied = np.flatnonzero(left_nodes(copies, nodes))  # copy k: node n + 1 + k of the graph
    columns = np.concatenate([nodes, graph.n_nodes - len(copies) + copied])
    forest = shortest_path_forest(graph, landmarks)
    tree = (forest.dist_m, forest.prev, forest.first, forest.turn_rad)
    way, fragile = way_past(graph.xy_m, robot, heading, WAY_HALF_WIDTH_M, WAY_SPREAD, WAY_GAP_M)
    if fragile:
        return None
    form = model.form(relation)
    scores = column_likelihoods(
        *(graph.xy_m, robot, heading, landmarks, p_l[landmarks], tree, robot_tree.dist_m),
        *(way, columns, form),
    )
    if not np.all(np.isfinite(scores)):
        return None
    scores = np.clip(np.where(reachable[columns], scores, 0.0), 0.0, 1.0)
    own = scores[: len(nodes)]
    at = np.searchsorted(nodes, copies[copied])
    own[at] = np.maximum(own[at], scores[len(nodes) :])
    return own


def left_nodes(copies: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """Which of ``copies`` (node indices) are among the ascending ``nodes`` (bool)."""
    if not len(copies):
        return np.zeros(0, dtype=bool)
    at = np.minimum(np.searchsorted(nodes, copies), len(nodes) - 1)
    return nodes[at] == copies


_WARMED: list[bool] = []


def warm(model: GroundingModel) -> None:
    """Compile ``column_likelihoods`` (or load it from numba's cache) once per process, with
    the argument types the grounder passes, so that no node pays for it (as
    ``grounding_warmup`` does for the full scoring's kernels): a hallway of six nodes."""
    if _WARMED:
        return
    poses = np.column_stack([2.0 * np.arange(6.0), np.zeros(6), np.zeros(6)])
    poses, edges = with_frontier(poses, tuple((k, k + 1) for k in range(5)))
    graph = GroundingGraph(poses[:, :2], edges, poses[:, 2])
    p_landmark = np.zeros(len(poses))
    p_landmark[[1, 2]] = 0.5
    none = np.flatnonzero(np.zeros(0, dtype=bool))
    _likelihoods(model, "down", graph, (2, 0.0), p_landmark, none, np.flatnonzero(p_landmark == 0))
    _WARMED.append(True)
