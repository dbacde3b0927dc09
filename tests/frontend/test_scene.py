"""MapScene on a real (short) tour: what it draws and that updates reuse handles."""

import numpy as np
import pytest

from core.mapping.occupancy import OCCUPIED, UNKNOWN, OccupancyGrid
from core.mapping.snapshot import EdgeSnapshot, NodeSnapshot, ParticleSnapshot
from core.mapping.topology import labelled_regions
from frontend import colours as palette
from frontend.camera import CANVAS_ASPECT as CANVAS
from frontend.camera import FIELD_OF_VIEW_RAD as FOV
from frontend.camera import MAP_SHARE as SHARE
from frontend.camera import top_down_camera
from frontend.geometry import ellipse_segments
from frontend.map_layers import grid_image
from frontend.node_layers import PIE_GAP_M, spaced_pies
from frontend.region_labels import region_names
from frontend.scene import MapScene
from tests.frontend.conftest import local_maps


def _edge_counts(particle) -> dict:
    counts = {}
    for edge in particle.edges:
        counts[edge.kind] = counts.get(edge.kind, 0) + 1
    return counts


def test_second_update_adds_only_the_new_nodes(server, early, later):
    scene = MapScene(server.scene)
    scene.update(early.snapshot, local_maps(early))
    first = dict(scene.nodes.items)
    n_early, n_later = len(early.snapshot.top.nodes), len(later.snapshot.top.nodes)
    assert n_later > n_early
    assert scene.registry()["nodes_created"] == n_early

    scene.update(later.snapshot, local_maps(later))
    registry = scene.registry()
    assert registry["nodes"] == registry["nodes_created"] == n_later
    assert all(scene.nodes.items[k] is item for k, item in first.items())  # not recreated
    assert registry["edges"] == _edge_counts(later.snapshot.top)
    assert registry["edge_handles_created"] == len(registry["edges"])  # one per kind
    assert registry["grid_created"] == 1

    scene.update(later.snapshot, local_maps(later))  # nothing new: nothing made
    assert scene.registry() == registry


def test_going_back_removes_nodes_without_recreating(server, early, later):
    scene = MapScene(server.scene)
    scene.update(later.snapshot, local_maps(later))
    scene.update(early.snapshot, local_maps(early))
    registry = scene.registry()
    n_early, n_later = len(early.snapshot.top.nodes), len(later.snapshot.top.nodes)
    assert registry["nodes"] == n_early
    assert registry["nodes_removed"] == n_later - n_early
    assert registry["nodes_created"] == n_later


def test_pies_only_above_nodes_language_touched(server, later):
    scene = MapScene(server.scene)
    scene.update(later.snapshot, local_maps(later))
    top = later.snapshot.top
    informative = {node.id for node in top.nodes if node.informative}
    assert informative and len(informative) < len(top.nodes)
    shown = set(scene.pies.items)
    assert shown == {node.id for node in spaced_pies(top.nodes)}
    assert shown <= informative and len(shown) >= 3
    # No two pies overlap; every informative node left out is near a shown pie.
    xy = {node.id: np.array(node.pose[:2]) for node in top.nodes}
    assert all(np.linalg.norm(xy[a] - xy[b]) >= PIE_GAP_M for a in shown for b in shown if a < b)
    assert all(min(np.linalg.norm(xy[k] - xy[s]) for s in shown) < PIE_GAP_M for k in informative)
    for k in shown:
        wedge_colours = {tuple(w.color) for w in scene.pies.items[k].wedges}
        assert (
            scene.colours.colour(max(top.nodes[k].labels, key=top.nodes[k].labels.get))
            in wedge_colours
        )


def test_nodes_are_coloured_by_their_likeliest_label_and_stay_so(server, early, later):
    scene = MapScene(server.scene)
    scene.update(early.snapshot, local_maps(early))
    lobby = scene.colours.colour("elevator lobby")
    scene.update(later.snapshot, local_maps(later))
    assert scene.colours.colour("elevator lobby") == lobby
    for node, label in zip(later.snapshot.top.nodes, later.snapshot.top.most_likely_labels()):
        expected = palette.UNLABELLED if label is None else scene.colours.colour(label)
        assert tuple(scene.nodes.items[node.id].marker.color) == expected
    assert set(scene.registry()["regions"]) == {
        label for label in later.snapshot.top.most_likely_labels() if label
    }


def test_ellipses_are_the_node_frame_covariance_under_the_heading(server, later):
    scene = MapScene(server.scene)
    scene.update(later.snapshot, local_maps(later))
    node = later.snapshot.top.nodes[-1]
    item = scene.nodes.items[node.id]
    expected = ellipse_segments(np.asarray(node.covariance)[:2, :2], z_m=0.05)
    assert np.allclose(item.ellipse.points, expected, atol=1e-5)
    c, s = np.cos(node.pose[2] / 2), np.sin(node.pose[2] / 2)
    assert np.allclose(item.frame.wxyz, [c, 0, 0, s])
    assert np.allclose(item.frame.position[:2], node.pose[:2])


def test_route_and_selection_follow_the_map(server, later):
    scene = MapScene(server.scene)
    scene.update(later.snapshot, local_maps(later))
    clicked = []
    scene.node_click_listeners.append(clicked.append)
    x, y, _ = later.snapshot.top.nodes[5].pose
    scene._clicked_ground(x + 0.3, y - 0.2)  # a click on the grid picks the nearest node
    assert clicked == [5] and scene.ring.handle is not None
    scene.show_route((0, 1, 2))
    assert scene.route.handle.points.shape == (2, 2, 3)
    scene.show_route(())
    assert scene.route.handle is None


def test_truth_is_dashed_and_optional(server, later):
    scene = MapScene(server.scene)
    path = later.snapshot.top.poses()[:, :2]
    scene.update(later.snapshot, local_maps(later), true_path_xy=path)
    assert len(scene.truth.handle.points) > len(path)  # cut into dashes
    scene.update(later.snapshot, local_maps(later))
    assert scene.truth.handle is None


def test_grid_image_shades_and_orientation():
    cells = np.zeros((2, 3), dtype=np.int8)
    cells[0, 0], cells[1, 2] = UNKNOWN, OCCUPIED
    image = grid_image(OccupancyGrid(cells, 0.1, (0.0, 0.0)))
    assert image.shape == (2, 3, 3)
    assert tuple(image[0, 0]) == palette.GRID_UNKNOWN  # row 0 is the smallest y
    assert tuple(image[1, 2]) == palette.GRID_OCCUPIED
    assert tuple(image[0, 1]) == palette.GRID_FREE


def _node(k: int, x_m: float, label: str | None) -> NodeSnapshot:
    counts = {label: 1.0} if label else {}
    shares = {"gym": 0.5, "hall": 0.5} if label is None else {label: 0.8}
    return NodeSnapshot(k, float(k), (x_m, 0.0, 0.0), ((0.0,) * 3,) * 3, shares, counts)


def test_region_names_join_nearby_regions_of_one_label():
    # gym, hall, gym along a corridor (one region each: the hall node splits them), then a
    # hall and a gym 15 m apart: labelled_regions finds three gyms, the screen names two.
    xs = (0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 20.0, 35.0)
    labels = ("gym", "gym", "gym", "hall", "gym", "gym", "hall", "gym")
    nodes = tuple(_node(k, x, label) for k, (x, label) in enumerate(zip(xs, labels)))
    edges = tuple(EdgeSnapshot(k, k + 1, "temporal") for k in range(len(nodes) - 1))
    particle = ParticleSnapshot(0, 1.0, nodes, edges)
    assert [r.label for r in labelled_regions(particle)] == ["gym", "hall", "gym", "hall", "gym"]
    names = region_names(particle)
    assert [(name.label, len(name.regions)) for name in names] == [
        ("gym", 2),
        ("hall", 1),
        ("hall", 1),
        ("gym", 1),
    ]
    assert names[0].xy == pytest.approx((np.mean([0, 1, 2, 4, 5]), 0.0))
    assert names[3].xy == pytest.approx((35.0, 0.0))


def test_region_names_cover_every_labelled_region_once(later):
    top = later.snapshot.top
    regions = labelled_regions(top)
    names = region_names(top)
    assert sorted(r.nodes for name in names for r in name.regions) == [r.nodes for r in regions]
    for name in names:
        members = [k for r in name.regions for k in r.nodes]
        assert name.xy == pytest.approx(tuple(top.poses()[members, :2].mean(axis=0)))
        assert {r.label for r in name.regions} == {name.label}


def test_camera_looks_down_at_the_map():
    position, target = top_down_camera(np.array([0.0, 0.0, 40.0, 20.0]))
    assert position[2] > 10 and target[2] == 0
    assert np.hypot(*(position[:2] - target[:2])) < 0.02 * position[2]  # nearly vertical
    assert target[0] > 20  # the map sits left of the GUI panel


def test_a_map_before_its_first_node_is_empty(server, later):
    from app.session.publisher import EMPTY_SNAPSHOT

    scene = MapScene(server.scene)
    scene.update(later.snapshot, local_maps(later))
    scene.update(EMPTY_SNAPSHOT, ())
    registry = scene.registry()
    assert registry["nodes"] == registry["pies"] == 0 and registry["regions"] == []
    assert scene.robot.pose is None and scene.grid.handle.visible is False
    scene.update(later.snapshot, local_maps(later))
    assert scene.registry()["nodes"] == len(later.snapshot.top.nodes)
    scene.flush()  # the grid is redrawn at most once a second; flush draws it now
    assert scene.grid.handle.visible is True


def test_the_camera_fits_the_browsers_canvas_left_of_the_panel():
    from types import SimpleNamespace

    from frontend.camera import PANEL_PX, view_of

    assert view_of(None) == (CANVAS, SHARE, FOV)
    reported = SimpleNamespace(update_timestamp=1.0, image_width=1024, aspect=1024 / 768, fov=1.2)
    aspect, share, fov = view_of(reported)
    assert (aspect, fov) == (1024 / 768, 1.2) and share == pytest.approx(1 - PANEL_PX / 1024)
    extent = np.array([0.0, 0.0, 40.0, 20.0])
    position, target = top_down_camera(extent, aspect, share, fov)
    # The visible width at the target's height covers the map inside the left share.
    seen_height = 2 * position[2] * np.tan(fov / 2)
    seen_width = seen_height * aspect
    left_edge = target[0] - seen_width / 2
    assert left_edge <= 0.0 and left_edge + share * seen_width >= 40.0


def test_layers_hide_as_groups(server, later):
    from frontend.scene import LAYERS

    scene = MapScene(server.scene)
    scene.update(later.snapshot, local_maps(later))
    groups = {group for group in LAYERS.values() if group is not None}
    assert set(scene.layers) == groups and all(f.visible for f in scene.layers.values())
    scene.show_layer("pies", False)
    assert scene.layers["pies"].visible is False and scene.layers["grid"].visible is True
    # every pie hangs under the group frame that was hidden
    assert all(item.frame.name.startswith("/map/pies/") for item in scene.pies.items.values())
    assert scene.grid.handle.name == "/map/grid/image"
    scene.show_layer("pies", True)
    assert scene.layers["pies"].visible is True
