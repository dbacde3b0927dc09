"""The front end on real scans: it removes odometry error that a reference measures, and
missing or max-range returns never become obstacle points."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from core.config import EngineConfig
from core.evaluation.metrics import relation_error
from core.mapping.front_end import REJECTED_BEFORE_INSERT, FrontEnd, NoFrontEnd, PoseSource
from core.mapping.local_maps import scan_points_base, voxel_downsample
from core.mapping.nodes import Node, NodeBuilder
from core.se2 import between, compose, transform_points
from core.tours.format import ScanMessage, TruePoseMessage, TrueRelationMessage
from core.tours.io import TourReader
from core.tours.log_readers.conversion import convert_log

DATA = Path(__file__).parents[1] / "data"
CONFIG = EngineConfig()


def front_end() -> FrontEnd:
    return FrontEnd(CONFIG.front_end, CONFIG.matcher, CONFIG.odometry)


def scan_poses(
    tour: Path, poses: PoseSource, spacing_m: float = 2.0
) -> tuple[dict[float, np.ndarray], list[Node], list]:
    """(pose of every scan by time, the nodes, the tour's truth messages) with a pose source."""
    with TourReader(tour) as reader:
        builder = NodeBuilder(reader.header.laser, spacing_m, CONFIG.local_map_max_range_m, poses)
        nodes, truth = [], []
        for message in reader:
            nodes.extend(builder.feed(message))
            if isinstance(message, (TruePoseMessage, TrueRelationMessage)):
                truth.append(message)
        last = builder.finish()
    nodes += [last] if last is not None else []
    at = {
        t: compose(node.T_odom_node, T_node_scan)
        for node in nodes
        for t, T_node_scan in zip(node.scan_t, node.T_node_scans)
    }
    return at, nodes, truth


@pytest.fixture(scope="module")
def aces(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("aces") / "aces_head.jsonl"
    convert_log(DATA / "aces_head.clf", out, relations=DATA / "aces_head.relations")
    return out


@pytest.fixture(scope="module")
def intel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("intel") / "intel_head.jsonl"
    convert_log(DATA / "intel_head260.clf.gz", out, reference=DATA / "intel_corrected_head.log.gz")
    return out


def test_front_end_reduces_the_aces_relation_error(aces: Path) -> None:
    raw, _, truth = scan_poses(aces, NoFrontEnd())
    corrected, _, _ = scan_poses(aces, front_end())
    relations = [(m.t1, m.t2, np.array([m.dx, m.dy, m.dtheta])) for m in truth]
    before, after = relation_error(raw, relations), relation_error(corrected, relations)
    assert before["relations_used"] == after["relations_used"] == 8
    # odometry's heading error (1.07 deg mean) shrinks by a third or more; translation holds
    assert before["rot_mean_deg"] > 1.0
    assert after["rot_mean_deg"] < 0.7 * before["rot_mean_deg"]
    assert after["trans_mean_m"] < before["trans_mean_m"] + 0.005


def rigid_rmse(estimated: np.ndarray, reference: np.ndarray) -> float:
    """RMSE (m) of positions (n, 2) after the best rigid 2D alignment."""
    a, b = estimated - estimated.mean(axis=0), reference - reference.mean(axis=0)
    u, _, vt = np.linalg.svd(a.T @ b)
    rotation = (u @ np.diag([1.0, np.sign(np.linalg.det(u @ vt))]) @ vt).T
    return float(np.sqrt(np.mean(np.sum((a @ rotation.T - b) ** 2, axis=1))))


def test_front_end_follows_the_corrected_intel_log(intel: Path) -> None:
    raw, _, truth = scan_poses(intel, NoFrontEnd())
    corrected, _, _ = scan_poses(intel, front_end())
    assert len(truth) == 10
    reference = np.array([[m.x, m.y, m.theta] for m in truth])
    errors = {}
    for name, poses in (("raw", raw), ("corrected", corrected)):
        estimated = np.array([poses[m.t] for m in truth])
        drift = between(between(reference[0], reference[-1]), between(estimated[0], estimated[-1]))
        errors[name] = (rigid_rmse(estimated[:, :2], reference[:, :2]), abs(drift[2]))
    # raw odometry: 0.080 m and 5.7 deg of heading drift over these scans
    assert errors["raw"][0] > 0.07 and errors["raw"][1] > np.radians(5.0)
    assert errors["corrected"][0] < 0.7 * errors["raw"][0]
    assert errors["corrected"][1] < 0.5 * errors["raw"][1]


def test_no_return_is_ever_a_point(tmp_path: Path) -> None:
    """CSAIL writes 81.91 m for "no return" (1,653 of them in these 22 scans): none may
    appear in a local map or in the front end's submap, which stay within the local range."""
    tour = tmp_path / "csail_head.jsonl"
    convert_log(DATA / "csail_head.clf", tour)
    with TourReader(tour) as reader:
        missing = sum(r is None for m in reader if isinstance(m, ScanMessage) for r in m.ranges)
    assert missing == 1653
    poses = front_end()
    at, nodes, _ = scan_poses(tour, poses)
    reach = CONFIG.local_map_max_range_m + max(n.travelled_m for n in nodes) + 2.0
    for node in nodes:
        assert np.all(np.linalg.norm(node.local_map.points_node, axis=1) < reach)
    assert poses.submap_points().shape[0] > 100
    first = next(iter(at.values()))
    assert np.all(np.linalg.norm(poses.submap_points() - first[:2], axis=1) < reach)


def test_without_the_front_end_nodes_sit_on_raw_odometry(aces: Path) -> None:
    raw, nodes, _ = scan_poses(aces, NoFrontEnd())
    with TourReader(aces) as reader:
        odometry = {
            m.t: np.array([m.odom.x, m.odom.y, m.odom.theta])
            for m in reader
            if isinstance(m, ScanMessage) and m.odom is not None
        }
    assert all(node.step_covariance is None for node in nodes)
    for node in nodes:
        assert np.array_equal(node.T_odom_node, odometry[node.t])


def test_temporal_steps_carry_the_front_end_covariance(aces: Path) -> None:
    _, nodes, _ = scan_poses(aces, front_end(), spacing_m=0.5)
    assert len(nodes) >= 3 and nodes[0].step_covariance is None
    for node in nodes[1:]:
        assert node.step_covariance is not None
        sigmas = np.sqrt(np.diag(node.step_covariance))
        # a 0.5 m step matched scan by scan: centimetres and a fraction of a degree, not zero
        assert np.all(sigmas > 0) and sigmas[0] < 0.1 and sigmas[2] < np.radians(2.0)


def test_scans_of_either_geometry_land_on_the_same_walls(tmp_path: Path) -> None:
    """CSAIL sweeps alternating 361 and 180 beams: placed by the front end, each 180-beam
    sweep's returns lie on the walls of the full sweeps (within a few cm; read with the
    header's 361-beam geometry they would not)."""
    tour = tmp_path / "csail_subscans.jsonl"
    convert_log(DATA / "csail_subscans.clf.gz", tour)
    at, _, _ = scan_poses(tour, front_end())
    with TourReader(tour) as reader:
        header_laser = reader.header.laser
        scans = [m for m in reader if isinstance(m, ScanMessage)]
    full, sub = [], []
    for scan in scans:
        laser = scan.geometry(header_laser)
        mount = (laser.mount.x, laser.mount.y, laser.mount.theta)
        points = scan_points_base(
            scan.ranges_m(laser.range_max), laser.beam_angles_rad(), mount, 12.0
        )
        (sub if laser.beam_count == 180 else full).append(transform_points(points, at[scan.t]))
    assert len(full) == len(sub) == 80
    walls = voxel_downsample(np.concatenate(full), 0.02)
    distances = np.concatenate(
        [np.min(np.linalg.norm(walls[None] - p[::4, None], axis=2), axis=1) for p in sub]
    )
    # raw odometry: median 1.0 cm, 96.2 % within 10 cm; the front end: 0.8 cm, 99.1 %
    assert np.median(distances) < 0.015 and np.mean(distances < 0.1) > 0.98


def csail_first_scans(tmp_path: Path) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The first two odometry-stamped scans of the real CSAIL excerpt: base-frame points
    and odometry poses."""
    tour = tmp_path / "csail_head.jsonl"
    convert_log(DATA / "csail_head.clf", tour)
    with TourReader(tour) as reader:
        laser = reader.header.laser
        scans = [m for m in reader if isinstance(m, ScanMessage) and m.odom is not None][:2]
    mount = (laser.mount.x, laser.mount.y, laser.mount.theta)
    points = [
        scan_points_base(s.ranges_m(laser.range_max), laser.beam_angles_rad(), mount, 12.0)
        for s in scans
    ]
    odoms = [np.array([s.odom.x, s.odom.y, s.odom.theta]) for s in scans]
    return points, odoms


def test_a_match_on_the_window_edge_is_searched_wider(tmp_path: Path) -> None:
    """A real CSAIL scan whose odometry heading is 0.3 rad off (twice the window): the
    first search ends on the window's edge; the wider second search finds the pose the
    unperturbed scan gets, and a front end that may not widen stays on the edge."""
    points, odoms = csail_first_scans(tmp_path)
    turned = compose(odoms[1], np.array([0.0, 0.0, 0.3]))

    def second_pose(widen_factor: float, odom: np.ndarray) -> tuple[np.ndarray, FrontEnd]:
        settings = CONFIG.front_end.model_copy(update={"widen_factor": widen_factor})
        poses = FrontEnd(settings, CONFIG.matcher, CONFIG.odometry)
        poses.correct(odoms[0], points[0])
        return poses.correct(odom, points[1]), poses

    expected, _ = second_pose(2.5, odoms[1])
    widened, poses = second_pose(2.5, turned)
    stuck, narrow = second_pose(1.0, turned)
    assert poses.widened == 1 and narrow.widened == 0
    assert abs(between(expected, widened)[2]) < np.radians(1.0)
    assert np.hypot(*between(expected, widened)[:2]) < 0.05
    assert abs(between(expected, stuck)[2]) > 0.1


def test_a_rejected_scan_stays_out_of_the_submap(tmp_path: Path) -> None:
    """A real CSAIL scan whose odometry heading is a radian off is rejected: it keeps the
    prediction but leaves the submap as it was, so the next scan (true odometry) lands
    where it lands without the bad one. Rejected ``REJECTED_BEFORE_INSERT`` times in a row
    (new ground, not a bad prediction), scans enter the submap again."""
    points, odoms = csail_first_scans(tmp_path)
    turned = compose(odoms[1], np.array([0.0, 0.0, 1.0]))

    clean = front_end()
    clean.correct(odoms[0], points[0])
    expected = clean.correct(odoms[1], points[1])

    poses = front_end()
    poses.correct(odoms[0], points[0])
    before = poses.submap_points().copy()
    poses.correct(turned, points[1])
    assert poses.rejected == 1
    assert np.array_equal(poses.submap_points(), before)
    placed = poses.correct(odoms[1], points[1])
    assert np.hypot(*between(expected, placed)[:2]) < 0.01
    assert abs(between(expected, placed)[2]) < np.radians(0.1)

    stale = front_end()
    stale.correct(odoms[0], points[0])
    for _ in range(REJECTED_BEFORE_INSERT):
        stale.correct(turned, points[1])
    assert stale.rejected == REJECTED_BEFORE_INSERT
    assert len(stale.submap_points()) > len(before)
