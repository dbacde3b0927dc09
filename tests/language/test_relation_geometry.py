"""The geometric relation definitions behind the grounding corpus, on a hand-built corridor."""

from __future__ import annotations

import numpy as np

from core.language.grounding_graph import GroundingGraph, shortest_path_tree
from core.language.relation_geometry import relation_labels

# 21 nodes 2 m apart along +x; the hallway L is nodes 5-10; the robot at node 4 faces +x
XY = np.stack([np.arange(21) * 2.0, np.zeros(21)], axis=1)
GRAPH = GroundingGraph(XY, tuple((i, i + 1) for i in range(20)))
HALLWAY = np.arange(5, 11)
ROBOT = 4


def labels(relation: str, heading_rad: float = 0.0) -> np.ndarray:
    return relation_labels(
        relation, GRAPH, ROBOT, heading_rad, HALLWAY, True, shortest_path_tree(GRAPH, ROBOT)
    )


def test_down_the_hallway_is_just_past_its_end_ahead_of_the_robot() -> None:
    down = labels("down")
    assert down[11:14].tolist() == [1, 1, 1]  # within 6 m after leaving the hallway
    assert np.all(down[16:] == 0)  # more than 10 m after it
    assert np.all(down[:4] == 0) and np.all(down[HALLWAY] == 0)  # behind; the hallway itself
    assert down[ROBOT] == -1 and down[14] == -1  # the robot; the gap between


def test_down_the_hallway_behind_the_robot_is_false() -> None:
    assert not np.any(labels("down", heading_rad=np.pi) == 1)


def test_near_is_within_5_m_of_the_landmark_and_not_10_m() -> None:
    near = labels("near")
    assert near[3] == 1 and near[11] == 1 and near[12] == 1
    assert near[13] == -1 and near[0] == 0 and np.all(near[15:] == 0)
    assert np.all(near[HALLWAY] == 0)  # the landmark is not near itself


def test_through_and_past_are_beyond_the_landmark_never_back_on_the_robot_s_side() -> None:
    # a door L (nodes 9-11) in the corridor; the robot at node 6 faces it (+x)
    door = np.arange(9, 12)
    tree = shortest_path_tree(GRAPH, 6)
    for relation in ("through", "past"):
        found = relation_labels(relation, GRAPH, 6, 0.0, door, False, tree)
        assert found[13] == 1  # just beyond the door
        assert np.all(found[:6] == 0)  # behind the robot, on its side of the door
    # said inside the door, facing on: behind the robot is the near side
    inside = relation_labels("through", GRAPH, 11, 0.0, door, False, shortest_path_tree(GRAPH, 11))
    assert inside[14] == 1 and np.all(inside[:8] == 0)


def test_the_end_of_the_hallway_is_its_far_end_along_the_way_the_robot_faces() -> None:
    # a hallway along +x (nodes 0-10) with a room at its end (11-12, up +y), and a loop back
    # from the room along y=10 to the hallway's start: along the graph, the hallway's
    # farthest node from the robot is not its end, along the way ahead it is
    xy = np.array(
        [[2.0 * k, 0.0] for k in range(11)]
        + [[20.0, 2.0], [20.0, 4.0]]
        + [[20.0 - 4.0 * k, 10.0] for k in range(6)]
    )
    edges = [(i, i + 1) for i in range(len(xy) - 1)] + [(len(xy) - 1, 0)]
    graph = GroundingGraph(xy, tuple(edges))
    hallway = np.arange(0, 11)
    end = relation_labels(
        "at the end of", graph, 2, 0.0, hallway, True, shortest_path_tree(graph, 2)
    )
    assert end[11] == 1 and end[12] == 1  # the room at the far end
    assert np.all(end[hallway[hallway != 2]] == 0)  # the hallway itself is not the figure
    assert np.all(end[15:] == 0)  # the way back, far from the end
