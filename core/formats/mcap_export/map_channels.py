"""A mapped result (the top particle's graph, labels and occupancy grid) as Foxglove
messages in frame ``map``, written once at the end of the tour.

* ``/map/grid`` foxglove.Grid: one int8 field ``occupancy`` (ROS values: -1 unknown, 0
  free, 100 occupied), row 0 at the grid's origin (smallest y), as ``OccupancyGrid`` holds it.
* ``/map/graph`` foxglove.SceneUpdate: a sphere per node, a text per labelled node (its most
  likely label), and the edges as line lists coloured by kind (temporal grey, metric loop
  closures blue, semantic ones orange).
* ``/map/nodes`` foxglove.PosesInFrame: the node poses in order.
"""

from __future__ import annotations

import base64
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from core.formats.mcap_export.tour_channels import pose_of, time_of
from core.mapping.occupancy import OccupancyGrid

INT8 = 2
LINE_LIST = 2
EDGE_COLORS = {
    "temporal": {"r": 0.6, "g": 0.6, "b": 0.6, "a": 1.0},
    "metric": {"r": 0.1, "g": 0.4, "b": 1.0, "a": 1.0},
    "semantic": {"r": 1.0, "g": 0.55, "b": 0.0, "a": 1.0},
}
NODE_COLOR = {"r": 0.9, "g": 0.2, "b": 0.2, "a": 1.0}
TEXT_COLOR = {"r": 1.0, "g": 1.0, "b": 1.0, "a": 1.0}


@dataclass(frozen=True)
class MapLayers:
    """What a replay mapped, as plain data: node poses T_map_node (n, 3), edges (i, j, kind),
    each node's most likely label (None if uninformed), and the occupancy grid."""

    t_s: float
    T_map_nodes: np.ndarray
    edges: Sequence[tuple[int, int, str]]
    labels: Sequence[str | None]
    grid: OccupancyGrid


def _grid(layers: MapLayers) -> dict[str, Any]:
    grid = layers.grid
    rows, cols = grid.cells.shape
    x0, y0 = grid.origin_xy
    data = np.ascontiguousarray(grid.cells, dtype=np.int8).tobytes()
    return {
        "timestamp": time_of(layers.t_s),
        "frame_id": "map",
        "pose": pose_of(x0, y0, 0.0),
        "column_count": int(cols),
        "cell_size": {"x": grid.resolution_m, "y": grid.resolution_m},
        "row_stride": int(cols),
        "cell_stride": 1,
        "fields": [{"name": "occupancy", "offset": 0, "type": INT8}],
        "data": base64.b64encode(data).decode("ascii"),
    }


def _point(T: np.ndarray) -> dict[str, float]:
    return {"x": float(T[0]), "y": float(T[1]), "z": 0.0}


def _graph(layers: MapLayers) -> dict[str, Any]:
    poses = layers.T_map_nodes
    spheres = [
        {
            "pose": pose_of(float(T[0]), float(T[1]), float(T[2])),
            "size": {"x": 0.4, "y": 0.4, "z": 0.4},
            "color": NODE_COLOR,
        }
        for T in poses
    ]
    texts = [
        {
            "pose": pose_of(float(poses[k][0]), float(poses[k][1]) + 0.5, 0.0),
            "billboard": True,
            "font_size": 14.0,
            "scale_invariant": True,
            "color": TEXT_COLOR,
            "text": label,
        }
        for k, label in enumerate(layers.labels)
        if label
    ]
    lines = []
    for kind, color in EDGE_COLORS.items():
        points = [_point(poses[n]) for i, j, k in layers.edges if k == kind for n in (i, j)]
        if points:
            lines.append(
                {
                    "type": LINE_LIST,
                    "pose": pose_of(0.0, 0.0, 0.0),
                    "thickness": 0.08,
                    "scale_invariant": False,
                    "points": points,
                    "color": color,
                }
            )
    entity = {
        "timestamp": time_of(layers.t_s),
        "frame_id": "map",
        "id": "semantic_graph",
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "spheres": spheres,
        "lines": lines,
        "texts": texts,
    }
    return {"deletions": [], "entities": [entity]}


def map_messages(layers: MapLayers) -> Iterator[tuple[str, str, dict[str, Any]]]:
    """(topic, schema name, message) of the map layers."""
    yield "/map/grid", "foxglove.Grid", _grid(layers)
    yield "/map/graph", "foxglove.SceneUpdate", _graph(layers)
    poses = [pose_of(float(T[0]), float(T[1]), float(T[2])) for T in layers.T_map_nodes]
    nodes = {"timestamp": time_of(layers.t_s), "frame_id": "map", "poses": poses}
    yield "/map/nodes", "foxglove.PosesInFrame", nodes
