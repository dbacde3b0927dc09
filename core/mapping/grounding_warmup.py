"""The grounder's and the proposals' compiled kernels loaded at engine start, not in a node.

numba compiles a kernel at its first call (or loads it from the cache beside its module):
in a fresh install the grounder's kernels (``core.language.graph_kernels``' Dijkstra, its
forest and edge arrays, ``feature_kernels.pair_features``, ``place_kernels``' runs and
lanes of the path) and the distance proposals' integrand (``proposals._closeness``) took
about 5 s to compile at the first node that grounded a description or proposed an edge
(the place kernels alone: about 1 s at campus_large's node 8), and loading them from the
cache still takes a fraction of a second per process. ``warm`` runs one small grounding
of a synthetic hallway and one distance proposal, once per process, through the same
functions and with the same argument types (dtypes, layouts, read-only flags) the
engine's calls use (``allocentric.AllocentricGrounder`` and
``Engine._distance_probabilities``), so no later call compiles. Like
``core.mapping.warmup`` for the matcher.
"""

from __future__ import annotations

import functools

import numpy as np

from core.config import EngineConfig
from core.language.grounding import load_default
from core.language.grounding_graph import (
    GroundingGraph,
    lane,
    path_run,
    shortest_path_tree,
    step_headings,
    within,
)
from core.mapping.proposals import distance_probabilities, world_position_covariances

_NODES = 12  # a hallway of 12 nodes 2 m apart, turning left into a side hallway at node 8
_RELATION = "down"


def warm(config: EngineConfig) -> None:
    """Compile or load the kernels a run of ``config`` calls: the distance proposals'
    always, the grounder's when allocentric descriptions are grounded."""
    _warm_proposals(config.proposals.gamma)
    if config.allocentric_labels:
        _warm_grounding()


@functools.cache
def _warm_proposals(gamma: float) -> None:
    poses = _hallway()
    covariances = world_position_covariances(poses, np.tile(np.eye(3) * 0.01, (len(poses), 1, 1)))
    old = len(poses) - 3
    distance_probabilities(
        poses[-1, :2], covariances[-1], poses[:old, :2], covariances[:old], float(gamma)
    )


@functools.cache
def _warm_grounding() -> None:
    # as the grounder builds it: the poses (a fresh array) with a frontier node, xy a view
    poses = _hallway()
    frontier = poses[-1] + [2.0, 0.0, 0.0]
    poses = np.vstack([poses, frontier])
    edges = tuple((k, k + 1) for k in range(len(poses) - 1))
    xy, said = poses[:, :2], 2
    named = np.zeros(len(poses), dtype=bool)
    named[10] = True  # a node in the side hallway heard the figure's label
    within(xy, named, 3.0)
    run = path_run(xy, said, headings=step_headings(xy))  # the place the words were said in
    lane(xy, said, run=run)
    graph = GroundingGraph(poses[:, :2], edges, poses[:, 2])
    shortest_path_tree(graph, said)
    p_landmark = np.zeros(len(poses))
    p_landmark[[1, 2, 3]] = [0.2, 0.5, 0.3]
    load_default().figure_likelihoods(_RELATION, graph, said, float(poses[said, 2]), p_landmark)


def _hallway() -> np.ndarray:
    """Node poses (n, 3): east along y = 0, then north from (16, 0)."""
    east = [(2.0 * k, 0.0, 0.0) for k in range(9)]
    north = [(16.0, 2.0 * k, np.pi / 2) for k in range(1, _NODES - 8)]
    return np.array(east + north, dtype=float)
