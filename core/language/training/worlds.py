"""The worlds the grounding corpus is drawn from, each as the topology the engine builds.

Worlds are the simulated sample tours (``sample_tours/sources/*/world.json`` with their
``route.json``). Each world's topology is the one the engine builds: nodes every 2 m along
the route (the sample route's waypoints, densified), temporal edges between consecutive
nodes, plus revisit edges between nodes within 2.5 m whose segment is free. Every node gets
its ground-truth region; the robot's heading is the route's direction of travel.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.language.grounding_graph import GroundingGraph
from core.tours.format import Region
from core.tours.recipes import NarrationEntry, NarrationSpec, RouteSpec, WorldSpec, load_spec
from core.tours.samples import sample_tours_dir
from core.tours.simulation.world import World, point_in_polygon, world_from_spec

NODE_SPACING_M = 2.0
REVISIT_RADIUS_M = 2.5


@dataclass(frozen=True)
class TourWorld:
    """A world's route topology: ``graph``, ``region (n,)`` index into ``regions`` or -1."""

    name: str
    graph: GroundingGraph
    region: np.ndarray
    regions: tuple[Region, ...]
    waypoint_node: tuple[int, ...]

    @property
    def heading_rad(self) -> np.ndarray:
        """The direction of travel at every node (n,), radians."""
        if self.graph.heading_rad is None:
            raise ValueError(f"world {self.name!r}: its route graph has no headings")
        return self.graph.heading_rad

    def nodes_of(self, region_id: str) -> np.ndarray:
        """The nodes inside the region with this id (none for an unknown id)."""
        ids = [r.id for r in self.regions]
        return (
            np.flatnonzero(self.region == ids.index(region_id))
            if region_id in ids
            else np.array([], dtype=int)
        )


def route_graph(
    world: World, waypoints_m: list[tuple[float, float]]
) -> tuple[GroundingGraph, tuple[int, ...]]:
    """Nodes every NODE_SPACING_M along the route, temporal and free revisit edges; and the
    node nearest each waypoint."""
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


def load_tour_worlds(
    sources: Path | None = None, only: set[str] | None = None
) -> list[tuple[TourWorld, list[NarrationEntry]]]:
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
        region = _node_regions(graph, world.regions)
        tour_world = TourWorld(folder.name, graph, region, world.regions, waypoint_node)
        result.append((tour_world, _allocentric_entries(folder)))
    return result


def _node_regions(graph: GroundingGraph, regions: tuple[Region, ...]) -> np.ndarray:
    """Per node the index of the first region holding it, or -1."""
    return np.array(
        [
            next((k for k, r in enumerate(regions) if point_in_polygon(tuple(p), r.polygon)), -1)
            for p in graph.xy_m
        ]
    )


def _allocentric_entries(folder: Path) -> list[NarrationEntry]:
    """The guide's allocentric narration entries said at a waypoint."""
    return [
        e
        for n in sorted(folder.glob("narration*.json"))
        for e in load_spec(n, NarrationSpec).entries
        if e.meaning is not None and e.meaning.kind == "allocentric" and e.at_waypoint is not None
    ]
