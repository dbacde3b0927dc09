"""What a session exports: result JSON, ROS map pair, g2o pose graph, regions, routes.

This module gathers the data from an engine or a snapshot; the file formats are written by
``core.formats`` (``ros_map``, ``g2o``).

- ``result.json``: the keys of ``replay --out`` (tour, mode, config, snapshot, timing,
  metrics, language), metrics from the ground truth the session has fed so far.
- ``map.pgm`` + ``map.yaml``: the top particle's occupancy grid as a ROS map_server pair.
- ``graph.g2o``: the top particle's mean poses (VERTEX_SE2) and its edges (EDGE_SE2): the
  relative mean pose with the information matrix of its marginal under the particle's
  Gaussian.
- ``regions.json``: per label, the groups of nodes whose likeliest label it is and that
  the top particle's topology connects, with centroid and mean probability.
- ``route``: shortest path through the top particle's topology from the newest node to
  the likeliest node of a label (edge length: distance between the mean poses).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from core.errors import SemanticMapsError
from core.evaluation.ground_truth import TruthRecorder
from core.evaluation.replay import ReplayResult, evaluate
from core.formats import g2o
from core.formats.g2o import G2oEdge
from core.mapping.engine import Engine
from core.mapping.occupancy import OccupancyGrid, occupancy_grid
from core.mapping.snapshot import ParticleSnapshot, Snapshot
from core.mapping.topology import NoRoute, find_route, labelled_regions
from core.se2 import between
from core.tours.format import TourHeader


class UnknownLabel(SemanticMapsError):
    """A route to a place nobody has described."""


class EmptyMap(SemanticMapsError):
    """An export asked of a session that has no node yet."""


def _snapshot(engine: Engine, with_covariance: bool = True) -> Snapshot:
    if not engine.particles:
        raise EmptyMap("the map has no node yet: feed or play the tour first")
    return engine.snapshot(with_covariance)


def _top(snapshot: Snapshot) -> ParticleSnapshot:
    if not snapshot.particles or not snapshot.top.nodes:
        raise EmptyMap("the map has no node yet: feed or play the tour first")
    return snapshot.top


# --- result.json ---


def result_dict(tour: str, engine: Engine, header: TourHeader, truth: TruthRecorder) -> dict:
    """The ``replay --out`` JSON of the engine as it is now (worker thread).

    ``truth``: the ground truth the session has fed so far (the tour file is not read again).
    """
    snapshot = _snapshot(engine)
    reach_m = 2 * engine.config.local_map_max_range_m
    ground_truth = truth.ground_truth(header, engine.nodes, reach_m)
    metrics = evaluate(engine, snapshot, ground_truth)
    return ReplayResult(tour, engine.config, engine, snapshot, ground_truth, metrics).to_dict()


# --- ROS map_server pair (written by core.formats.ros_map) ---


def top_grid(engine: Engine, resolution_m: float = 0.1) -> OccupancyGrid:
    """The occupancy grid of the engine's top particle now (worker thread)."""
    top = _top(_snapshot(engine, with_covariance=False))
    maps = [node.local_map for node in engine.nodes[: len(top.nodes)]]
    return occupancy_grid(top.poses(), maps, resolution_m)


# --- g2o (written by core.formats.g2o) ---


def top_graph(engine: Engine) -> tuple[np.ndarray, list[G2oEdge]]:
    """The top particle's mean poses (n, 3) and its edges, newest node last (worker thread)."""
    top = _top(_snapshot(engine, with_covariance=False))
    graph = engine.particles[top.index].pose_graph
    poses = top.poses()
    edges = [
        G2oEdge(e.i, e.j, between(poses[e.i], poses[e.j]), graph.relative(e.i, e.j)[1])
        for e in sorted(top.edges, key=lambda e: (e.j, e.i))
    ]
    return poses, edges


def g2o_text(engine: Engine) -> str:
    """The top particle's pose graph in g2o format (worker thread)."""
    return g2o.g2o_text(*top_graph(engine))


# --- regions and routes (from a published snapshot; the rules live in core.mapping.topology) ---


def regions(snapshot: Snapshot) -> dict:
    """Labelled regions of the top particle: connected nodes sharing their likeliest label."""
    top = _top(snapshot)
    found = [dataclasses.asdict(region) for region in labelled_regions(top)]
    for region in found:
        region["nodes"], region["centroid_xy"] = list(region["nodes"]), list(region["centroid_xy"])
    return {"vocabulary": list(snapshot.vocabulary), "particle": top.index, "regions": found}


def route(snapshot: Snapshot, to_label: str) -> dict:
    """From the robot (newest node) to the likeliest node of ``to_label``, via the topology."""
    top = _top(snapshot)
    try:
        found = find_route(top, to_label)
    except NoRoute as error:
        raise UnknownLabel(str(error)) from None
    poses = top.poses()
    return {
        "label": found.label,
        "from": found.nodes[0],
        "to": found.nodes[-1],
        "probability": found.probability,
        "nodes": list(found.nodes),
        "poses": [[float(v) for v in poses[k]] for k in found.nodes],
        "length_m": found.length_m,
    }
