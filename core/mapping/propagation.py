"""Which labels a new edge carries from one end to the other (paper 4.3's propagation).

The paper adds Δα = 0.5 of a label heard directly at one end of a new edge to the other
end: it reads the edge as saying that its two ends are one place, so what the guide called
one is what the other is. A temporal edge joins the next step of the walk, a few metres on;
a loop closure joins whatever the scan matcher aligned, and it aligns a room with the
hallway seen through its door as readily as two visits of one room (campus_large: a
cafeteria node and a hallway node 6 m apart, through the cafeteria's door). There the two
ends are two places, and the label would name the wrong one.

So an edge carries a label only to an end that lies in the place the label names, in the
particle's own map (after the edge's constraint is applied), whatever the edge's kind:

- an end that heard the same label itself (the words made the two one place);
- an end within ``NAMED_PLACE_M`` of the node that heard it: the place around that node,
  as ``core.mapping.figure_places`` has it for the figure prior;
- a farther end when the straight way to it stays in one open space: it crosses no wall,
  through a doorway in it or through it (``core.mapping.doorways``). A hallway runs on for
  many metres and a large lobby spans ten, but a room ends at its walls and its door.

With ``labels.propagate_through_open_space`` off (the default), the third way is closed:
only the place around the node that heard the label counts. Open space is no proof of one
place: lobbies, an amphitheater and a cafeteria open onto hallways through gaps wider than
a door or with no wall at all, and a loop closure 5-8 m across such an opening carried their
names into the hallway (campus_large, seeds 0-5: every wrong flow into a hallway node came
from a metric loop closure; at seed 0 a cafeteria node's name reached a hallway node 6.0 m
away).

Only the place around the node that heard the label: a guide names a room once inside it,
and the node a step before, in the hallway outside, is near that node too, but the temporal
edge to it came before the words and carried nothing. A temporal edge is at most one node
spacing long, so along the walk the paper's rule is unchanged while the spacing is under
``NAMED_PLACE_M``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from core.config import LabelSettings
from core.mapping.doorways import doorway_between
from core.mapping.figure_places import NAMED_PLACE_M
from core.mapping.labels import NodeLabels
from core.mapping.nodes import Node
from core.mapping.particles import Particle
from core.se2 import transform_points


def in_named_place(
    labels: NodeLabels,
    poses: np.ndarray,
    nodes: Sequence[Node],
    source: int,
    target: int,
    label: int,
    open_space: bool = True,
) -> bool:
    """Whether node ``target`` lies in the place that ``label``, heard directly at node
    ``source``, names (module text), node poses ``poses (n, 3)`` the particle's; without
    ``open_space`` only the place around ``source`` counts, not the open space beyond it."""
    if label in labels.directly_observed(target):
        return True
    a_xy, b_xy = poses[source, :2], poses[target, :2]
    if np.hypot(*(b_xy - a_xy)) <= NAMED_PLACE_M:
        return True
    return open_space and not doorway_between(walls_near(poses, nodes, a_xy, b_xy), a_xy, b_xy)


def walls_near(
    poses: np.ndarray, nodes: Sequence[Node], a_xy: np.ndarray, b_xy: np.ndarray
) -> np.ndarray:
    """Laser points (m, 2), world frame, within ``NAMED_PLACE_M`` of the box around the
    segment a–b, from the local maps of the nodes within ``NAMED_PLACE_M`` of it."""
    low, high = np.minimum(a_xy, b_xy) - NAMED_PLACE_M, np.maximum(a_xy, b_xy) + NAMED_PLACE_M
    near = _distance_to_segment(poses[: len(nodes), :2], a_xy, b_xy) <= NAMED_PLACE_M
    points = [
        transform_points(nodes[int(k)].local_map.points_node, poses[k])
        for k in np.flatnonzero(near)
    ]
    world = np.vstack([np.zeros((0, 2)), *points])
    return world[np.all((world >= low) & (world <= high), axis=1)]


def _distance_to_segment(xy: np.ndarray, a_xy: np.ndarray, b_xy: np.ndarray) -> np.ndarray:
    """Distance (n,) of points ``xy (n, 2)`` to the segment a–b."""
    ab = b_xy - a_xy
    u = np.clip((xy - a_xy) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    return np.asarray(np.linalg.norm(xy - (a_xy + u[:, None] * ab), axis=1), dtype=float)


def propagate_edge(
    particle: Particle,
    nodes: Sequence[Node],
    i: int,
    j: int,
    settings: LabelSettings,
) -> None:
    """A new edge i–j of ``particle`` (its pose graph already holding it): the labels
    heard directly at either end flow to the other end with ``settings.propagated_delta``;
    with ``settings.propagate_within_place`` (the default) only where that end lies in the
    place they name (module text; ``nodes`` hold the local maps;
    ``settings.propagate_through_open_space``: also an open space beyond it), else
    everywhere (the paper's rule). The poses are read only when an end heard something,
    which few nodes did, and without the open space only the two ends' poses."""
    labels, delta = particle.labels, settings.propagated_delta
    if not settings.propagate_within_place:
        labels.propagate(i, j, delta)
        return
    if not (labels.directly_observed(i) or labels.directly_observed(j)):
        return
    graph = particle.pose_graph
    if settings.propagate_through_open_space:
        poses = graph.poses()  # the walls near the way between the ends are read too
    else:  # ``in_named_place`` reads rows i and j only
        poses = np.zeros((max(i, j) + 1, 3))
        poses[i], poses[j] = graph.pose(i), graph.pose(j)
    labels.propagate(
        i,
        j,
        delta,
        lambda source, target, label: in_named_place(
            labels, poses, nodes, source, target, label, settings.propagate_through_open_space
        ),
    )
