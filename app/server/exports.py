"""What a session exports: result JSON, ROS map pair, g2o pose graph, regions, routes.

- ``result.json``: the keys of ``replay --out`` (tour, mode, config, snapshot, timing,
  metrics, language), metrics from the tour's ground truth as far as mapped.
- ``map.pgm`` + ``map.yaml``: the top particle's occupancy grid as a ROS map_server pair
  (P5, row 0 is the top: largest y; occupied 0, free 254, unknown 205; negate 0).
- ``graph.g2o``: the top particle's mean poses (VERTEX_SE2) and its edges (EDGE_SE2): the
  relative mean pose with the information matrix of its marginal under the particle's
  Gaussian (upper triangle, row-major).
- ``regions.json``: per label, the groups of nodes whose likeliest label it is and that
  the top particle's topology connects, with centroid and mean probability.
- ``route``: shortest path through the top particle's topology from the newest node to
  the likeliest node of a label (edge length: distance between the mean poses).
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np

from core.errors import SemanticMapsError
from core.evaluation.ground_truth import TruthRecorder, read_ground_truth
from core.evaluation.replay import ReplayResult, evaluate
from core.mapping.engine import Engine
from core.mapping.occupancy import FREE, OCCUPIED, OccupancyGrid, occupancy_grid
from core.mapping.snapshot import ParticleSnapshot, Snapshot
from core.mapping.topology import NoRoute, find_route, labelled_regions
from core.se2 import between
from core.tours.format import TourHeader

PIXEL = {OCCUPIED: 0, FREE: 254, -1: 205}
OCCUPIED_THRESH, FREE_THRESH = 0.65, 0.196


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


def result_dict(tour: str, engine: Engine, header: TourHeader, path) -> dict:
    """The ``replay --out`` JSON of the engine as it is now (worker thread)."""
    snapshot = _snapshot(engine)
    reach_m = 2 * engine.config.local_map_max_range_m
    truth = (
        read_ground_truth(path, engine.nodes, reach_m)
        if path is not None
        else TruthRecorder().ground_truth(header, engine.nodes, reach_m)
    )
    metrics = evaluate(engine, snapshot, truth)
    return ReplayResult(tour, engine.config, engine, snapshot, truth, metrics).to_dict()


# --- ROS map_server pair ---


def top_grid(engine: Engine, resolution_m: float = 0.1) -> OccupancyGrid:
    """The occupancy grid of the engine's top particle now (worker thread)."""
    top = _top(_snapshot(engine, with_covariance=False))
    maps = [node.local_map for node in engine.nodes[: len(top.nodes)]]
    return occupancy_grid(top.poses(), maps, resolution_m)


def pgm_bytes(grid: OccupancyGrid) -> bytes:
    """Binary PGM (P5) of a grid, top row = largest y as map_server expects."""
    pixels = np.full(grid.cells.shape, PIXEL[-1], dtype=np.uint8)
    pixels[grid.cells == FREE] = PIXEL[FREE]
    pixels[grid.cells == OCCUPIED] = PIXEL[OCCUPIED]
    rows, cols = pixels.shape
    return f"P5\n{cols} {rows}\n255\n".encode() + np.flipud(pixels).tobytes()


def map_yaml(grid: OccupancyGrid, image: str = "map.pgm") -> str:
    x0, y0 = grid.origin_xy
    return (
        f"image: {image}\nresolution: {grid.resolution_m:.6g}\n"
        f"origin: [{x0:.6f}, {y0:.6f}, 0.0]\nnegate: 0\n"
        f"occupied_thresh: {OCCUPIED_THRESH}\nfree_thresh: {FREE_THRESH}\n"
    )


def read_pgm(data: bytes) -> np.ndarray:
    """Pixels of a binary PGM (P5, 8 bit), shape (rows, cols)."""
    fields = re.match(rb"P5\s+(?:#[^\n]*\n\s*)*(\d+)\s+(\d+)\s+(\d+)\s", data)
    if fields is None or int(fields.group(3)) != 255:
        raise SemanticMapsError("not an 8-bit binary PGM (P5)")
    cols, rows = int(fields.group(1)), int(fields.group(2))
    return np.frombuffer(data[fields.end() :], dtype=np.uint8, count=rows * cols).reshape(
        rows, cols
    )


def read_map(yaml_text: str, pgm: bytes) -> OccupancyGrid:
    """A map_server pair back into a grid, with map_server's thresholds."""
    meta = dict(line.split(":", 1) for line in yaml_text.splitlines() if ":" in line)
    origin = [float(v) for v in meta["origin"].strip(" []").split(",")]
    occupancy = (255 - np.flipud(read_pgm(pgm)).astype(float)) / 255.0
    if int(meta["negate"]):
        occupancy = 1.0 - occupancy
    cells = np.full(occupancy.shape, -1, dtype=np.int8)
    cells[occupancy > float(meta["occupied_thresh"])] = OCCUPIED
    cells[occupancy < float(meta["free_thresh"])] = FREE
    return OccupancyGrid(cells, float(meta["resolution"]), (origin[0], origin[1]))


# --- g2o ---


def g2o_text(engine: Engine) -> str:
    """The top particle's pose graph in g2o format (worker thread)."""
    top = _top(_snapshot(engine, with_covariance=False))
    graph = engine.particles[top.index].pose_graph
    poses = top.poses()
    lines = [f"VERTEX_SE2 {k} {x:.9g} {y:.9g} {theta:.9g}" for k, (x, y, theta) in enumerate(poses)]
    for edge in sorted(top.edges, key=lambda e: (e.j, e.i)):
        dx, dy, dtheta = between(poses[edge.i], poses[edge.j])
        _, covariance = graph.relative(edge.i, edge.j)
        info = np.linalg.inv(covariance + 1e-12 * np.eye(3))
        upper = " ".join(f"{info[r, c]:.9g}" for r in range(3) for c in range(r, 3))
        lines.append(f"EDGE_SE2 {edge.i} {edge.j} {dx:.9g} {dy:.9g} {dtheta:.9g} {upper}")
    return "\n".join(lines) + "\n"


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
