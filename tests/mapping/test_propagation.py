"""With ``labels.propagate_within_place`` an edge carries a directly heard label only into
the place the label names; without it (the default) every new edge carries it (the paper's rule).

The map: a 10 m square room (x 0-10, y 0-10) with a 1 m door (y 4.5-5.5) in its east wall,
and a 3 m hallway (x 10-13) running north-south past the door. Every node's local map holds
all the walls (in its own frame), as a laser would see them without occlusion.
"""

from __future__ import annotations

import numpy as np
import pytest

from core.config import LabelSettings
from core.mapping.figure_places import NAMED_PLACE_M
from core.mapping.labels import NodeLabels
from core.mapping.local_maps import LocalMap
from core.mapping.nodes import Node
from core.mapping.particles import Edge, Particle
from core.mapping.pose_graph import Constraint, PoseGraph
from core.mapping.propagation import propagate_edge
from core.se2 import between

CAFETERIA, HALLWAY = 0, 1
WITHIN = LabelSettings(propagate_within_place=True, propagate_through_open_space=True)
STEP_M = 0.05


def _wall(a: tuple[float, float], b: tuple[float, float]) -> np.ndarray:
    count = int(np.hypot(b[0] - a[0], b[1] - a[1]) / STEP_M) + 1
    return np.linspace(a, b, count)


WALLS = np.vstack(
    [
        _wall((0, 0), (10, 0)),
        _wall((0, 10), (10, 10)),
        _wall((0, 0), (0, 10)),
        _wall((10, -5), (10, 4.5)),  # the room's east wall is the hallway's west wall
        _wall((10, 5.5), (10, 15)),
        _wall((13, -5), (13, 15)),
    ]
)


def world(xy: list[tuple[float, float]], walls: np.ndarray = WALLS) -> tuple[Particle, list[Node]]:
    """A particle whose nodes stand at ``xy`` (heading east), and their nodes, whose local
    maps hold ``walls`` (world m)."""
    poses = np.array([[x, y, 0.0] for x, y in xy])
    graph = PoseGraph(poses[0])
    particle = Particle(graph, NodeLabels())
    particle.labels.add_node()
    for j in range(1, len(poses)):
        graph.add_node(Constraint(j - 1, j, between(poses[j - 1], poses[j]), np.eye(3) * 1e-6))
        particle.labels.add_node()
        particle.add_edge(Edge.between(j - 1, j, "temporal"))
    nodes = [
        Node(k, float(k), float(k), pose, LocalMap(walls - pose[:2]))
        for k, pose in enumerate(poses)
    ]
    return particle, nodes


def test_a_room_s_label_stays_out_of_the_hallway_beyond_its_door() -> None:
    # 0: in the room, where "the cafeteria" is heard; 1: 2 m on; 2: in the room's far
    # corner, 6.7 m away; 3: in the hallway through the door, 5.5 m away
    particle, nodes = world([(6.0, 5.0), (8.0, 5.0), (1.5, 9.0), (11.5, 5.2)])
    particle.labels.observe(0, CAFETERIA, 1.0)
    for other in (1, 2, 3):  # loop closures from the room's node to each
        propagate_edge(particle, nodes, other, 0, WITHIN)
    evidence = particle.labels.evidence(1)[:, CAFETERIA]
    np.testing.assert_allclose(evidence, [1.0, 0.5, 0.5, 0.0])
    assert particle.labels.carried(0, CAFETERIA) == ((1, 0.5), (2, 0.5))


def test_a_hallway_s_label_runs_along_it_and_not_into_the_room() -> None:
    particle, nodes = world([(11.5, -3.0), (11.5, 12.0), (7.0, 5.0)])
    particle.labels.observe(0, HALLWAY, 1.0)
    propagate_edge(particle, nodes, 1, 0, WITHIN)  # 15 m up the hallway, past the door
    propagate_edge(particle, nodes, 2, 0, WITHIN)  # into the room: through the wall
    np.testing.assert_allclose(particle.labels.evidence(2)[:, HALLWAY], [1.0, 0.5, 0.0])


def test_an_end_that_heard_the_label_itself_is_in_the_place_whatever_lies_between() -> None:
    particle, nodes = world([(6.0, 5.0), (11.5, 5.2)])
    particle.labels.observe(0, CAFETERIA, 1.0)
    particle.labels.observe(1, CAFETERIA, 1.0)  # the guide named the door's far side so too
    propagate_edge(particle, nodes, 1, 0, WITHIN)
    np.testing.assert_allclose(particle.labels.evidence(1)[:, CAFETERIA], [1.5, 1.5])
    assert particle.labels.carried(1, CAFETERIA) == ((0, 0.5),)


def test_an_edge_between_nodes_that_heard_nothing_carries_nothing() -> None:
    particle, nodes = world([(2.0, 2.0), (3.0, 2.0), (4.0, 2.0)])
    propagate_edge(particle, nodes, 2, 0, WITHIN)
    assert not particle.labels.informative().any()


@pytest.mark.parametrize("offset_m", [NAMED_PLACE_M - 0.05, NAMED_PLACE_M + 0.05])
def test_near_the_node_that_heard_it_a_label_crosses_even_a_wall(offset_m: float) -> None:
    particle, nodes = world([(8.5, 7.0), (8.5 + offset_m, 7.0)])  # across the east wall
    particle.labels.observe(0, CAFETERIA, 1.0)
    propagate_edge(particle, nodes, 1, 0, WITHIN)
    expected = 0.5 if offset_m <= NAMED_PLACE_M else 0.0
    assert particle.labels.evidence(1)[1, CAFETERIA] == expected


def test_a_label_runs_on_where_the_hallway_narrows() -> None:
    # 4 m wide, then 1.4 m for 5 m, then 4 m again: the clearance along the middle falls
    # from 2 m to 0.7 m and back, but no wall crosses the way
    steps = [((0, 0), (6, 0), (6, 1.3), (11, 1.3), (11, 0), (17, 0))]
    steps.append(tuple((x, 4 - y) for x, y in steps[0]))
    walls = np.vstack([_wall(a, b) for step in steps for a, b in zip(step, step[1:])])
    particle, nodes = world([(2.0, 2.0), (15.0, 2.0)], walls)
    particle.labels.observe(0, HALLWAY, 1.0)
    propagate_edge(particle, nodes, 1, 0, WITHIN)
    np.testing.assert_allclose(particle.labels.evidence(2)[:, HALLWAY], [1.0, 0.5])


def test_with_the_papers_rule_every_new_edge_carries_the_label() -> None:
    particle, nodes = world([(6.0, 5.0), (11.5, 5.2)])  # through the door, as above
    particle.labels.observe(0, CAFETERIA, 1.0)
    propagate_edge(particle, nodes, 1, 0, LabelSettings(propagate_within_place=False))
    np.testing.assert_allclose(particle.labels.evidence(1)[:, CAFETERIA], [1.0, 0.5])
    assert particle.labels.carried(0, CAFETERIA) == ((1, 0.5),)


def test_without_open_space_only_the_place_around_the_node_that_heard_it_gets_the_label() -> None:
    # up the hallway: 2.5 m (in the place around node 0), 15 m (open space, no wall crossed)
    particle, nodes = world([(11.5, -3.0), (11.5, -0.5), (11.5, 12.0)])
    particle.labels.observe(0, HALLWAY, 1.0)
    for other in (1, 2):  # the default rule: near the node that heard it
        propagate_edge(particle, nodes, other, 0, LabelSettings())
    np.testing.assert_allclose(particle.labels.evidence(2)[:, HALLWAY], [1.0, 0.5, 0.0])
    assert particle.labels.carried(0, HALLWAY) == ((1, 0.5),)
