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
"""

from __future__ import annotations

import numpy as np

from core.language.grounding import canonical_relation
from core.language.grounding_graph import path_run, within
from core.language.lexicon import RELATIONS

# A label names the place around the node that heard it: the nodes within this (half a
# room; the evaluation counts nodes this close as one place, REVISIT_RADIUS_M).
NAMED_PLACE_M = 3.0
# Relations whose figure lies ahead, past or through the landmark, not behind the robot.
AHEAD = frozenset(RELATIONS) - {"near", "next to"}
MIN_FRONTIER_STEP_M = 1.0  # the virtual node is at least this far ahead of the newest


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
    frontier = np.array([ahead[0], ahead[1], last[2]])
    return np.vstack([poses, frontier]), (*edges, (n - 1, n))


def figure_places(
    xy: np.ndarray,
    heard: tuple[frozenset[int], ...],
    named: np.ndarray,
    said: int,
    run: np.ndarray,
    relation: str,
) -> np.ndarray:
    """The nodes (n,) bool that may be the figure (module text), given the labels each node
    heard directly (``heard``), the nodes that heard the figure's label (``named``), the node
    the words were said at and the run of the path (``run (n,)`` bool) they were said in."""
    otherwise = np.array([bool(labels) for labels in heard], dtype=bool) & ~named
    instance = within(xy, named, NAMED_PLACE_M)
    earlier = (np.arange(len(xy)) <= said) & ~instance
    allowed = (instance | ~within(xy, earlier, NAMED_PLACE_M)) & ~(
        within(xy, otherwise, NAMED_PLACE_M) & ~instance
    )
    start = int(np.argmax(run))  # the first node of the run the words were said in
    if canonical_relation(relation) in AHEAD and start > 0:
        came = path_run(xy, start - 1) & (np.arange(len(xy)) < start)
        allowed &= ~within(xy, came, NAMED_PLACE_M)
    return np.asarray(allowed, dtype=bool)
