import numpy as np
import pytest

from core.mapping.snapshot import EdgeSnapshot, NodeSnapshot, ParticleSnapshot
from core.mapping.topology import (
    NoRoute,
    find_route,
    labelled_regions,
    likeliest_node,
    shortest_path,
)

#   3 --- 2
#   |     |      0-1-2 along the bottom and right; 0-3-2 round the left and top;
#   0 --- 1      0-2 would be the diagonal, missing on purpose.
SQUARE = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0], [9.0, 9.0]])


def test_dijkstra_takes_the_shorter_way_round():
    edges = [(0, 1), (1, 2), (2, 3), (3, 0)]
    positions = SQUARE.copy()
    positions[3] = [0.0, 5.0]  # the left way is now longer
    route = shortest_path(positions, edges, 0, 2)
    assert route.nodes == (0, 1, 2)
    assert route.length_m == pytest.approx(8.0)


def test_dijkstra_unreachable_and_trivial():
    assert shortest_path(SQUARE, [(0, 1)], 0, 4) is None
    assert shortest_path(SQUARE, [(0, 1)], 1, 1).nodes == (1,)


def _node(k: int, labels: dict, counts: dict) -> NodeSnapshot:
    x, y = SQUARE[k]
    return NodeSnapshot(
        k, float(k), (x, y, 0.0), tuple(tuple(r) for r in np.eye(3)), labels, counts
    )


def test_route_to_label_runs_from_the_newest_node_to_the_likeliest():
    prior = {"gym": 0.5, "lab": 0.5}
    nodes = (
        _node(0, {"gym": 0.8, "lab": 0.2}, {"gym": 1.0}),
        _node(1, prior, {}),
        _node(2, {"gym": 0.6, "lab": 0.4}, {"gym": 0.5}),
        _node(3, prior, {}),
    )
    edges = tuple(EdgeSnapshot(i, j, "temporal") for i, j in [(0, 1), (1, 2), (2, 3)])
    particle = ParticleSnapshot(0, 1.0, nodes, edges)
    assert likeliest_node(particle, "gym") == 0
    assert likeliest_node(particle, "lab") == 2  # only nodes language touched count
    route = find_route(particle, " The Gym ")  # read as the guide says it
    assert route.nodes == (3, 2, 1, 0)
    assert route.label == "gym" and route.probability == pytest.approx(0.8)
    assert route.length_m == pytest.approx(12.0)
    with pytest.raises(NoRoute, match="no place called 'kitchen'.*known: gym, lab"):
        find_route(particle, "kitchen")


def test_ties_go_to_the_earliest_node_and_unconnected_places_say_so():
    even = {"gym": 0.7, "lab": 0.3}
    nodes = (_node(0, even, {"gym": 1.0}), _node(1, even, {"gym": 1.0}), _node(2, even, {}))
    particle = ParticleSnapshot(0, 1.0, nodes, (EdgeSnapshot(1, 2, "temporal"),))
    assert likeliest_node(particle, "gym") == 0
    with pytest.raises(NoRoute, match="node 0 .*not connected to the robot's node 2"):
        find_route(particle, "gym")


def test_regions_are_connected_nodes_sharing_their_likeliest_label():
    gym, lab = {"gym": 0.8, "lab": 0.2}, {"gym": 0.3, "lab": 0.7}
    nodes = (
        _node(0, gym, {"gym": 1.0}),
        _node(1, {"gym": 0.9, "lab": 0.1}, {"gym": 2.0}),
        _node(2, lab, {"lab": 1.0}),
        _node(3, gym, {"gym": 1.0}),  # a gym again, but not connected to the first
    )
    edges = tuple(EdgeSnapshot(i, j, "temporal") for i, j in [(0, 1), (1, 2)])
    regions = labelled_regions(ParticleSnapshot(0, 1.0, nodes, edges))
    assert [(r.label, r.nodes) for r in regions] == [("gym", (0, 1)), ("lab", (2,)), ("gym", (3,))]
    assert regions[0].likeliest_node == 1
    assert regions[0].probability == pytest.approx(0.85)
    assert regions[0].centroid_xy == pytest.approx((2.0, 0.0))
