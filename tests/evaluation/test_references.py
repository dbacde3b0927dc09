"""Sparse references (a corrected log's poses at some scans): per-node reference scans, ATE
at those scans, and the loop-closure check against the reference, on constructed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.evaluation.ground_truth import TruthRecorder
from core.evaluation.loop_checks import LOOP_ERROR_M, loop_closure_check
from core.evaluation.metrics import reference_ate_rmse, reference_scan_poses
from core.mapping.nodes import Node
from core.mapping.snapshot import EdgeSnapshot, NodeSnapshot, ParticleSnapshot
from core.se2 import between, compose, wrap_angle
from core.tours.format import LaserGeometry, Provenance, TourHeader, TruePoseMessage

HEADER = TourHeader(
    name="constructed",
    laser=LaserGeometry(
        angle_min=-math.pi / 2, angle_increment=math.pi / 180, beam_count=180, range_max=30.0
    ),
    provenance=Provenance(source="constructed", generator="test"),
    license="CC0-1.0",
)
# A 10 m square walked anticlockwise, a node every 2 m, each node with two scans 1 m apart.
TRUE_NODES = np.array(
    [[2.0 * k, 0.0, 0.0] for k in range(5)]
    + [[10.0, 2.0 * k, math.pi / 2] for k in range(5)]
    + [[10.0 - 2.0 * k, 10.0, math.pi] for k in range(5)]
    + [[0.0, 10.0 - 2.0 * k, -math.pi / 2] for k in range(6)]
)
STEP = np.array([1.0, 0.0, 0.0])  # the second scan, 1 m ahead in the node's frame


def _nodes() -> list[Node]:
    return [
        Node(
            id=k,
            t=10.0 * k,
            t_due=10.0 * k + 10.0,
            T_odom_node=pose,
            local_map=np.zeros((20, 2)),  # type: ignore[arg-type]  # only its length is read
            scan_t=(10.0 * k, 10.0 * k + 5.0),
            T_node_scans=np.array([np.zeros(3), STEP]),
        )
        for k, pose in enumerate(TRUE_NODES)
    ]


def _truth(referenced_second_scan: set[int]):
    """Reference poses at the first scan of most nodes, at the second of some, none for
    node 7 (as when a corrected log skips a stretch)."""
    recorder = TruthRecorder()
    for k, pose in enumerate(TRUE_NODES):
        if k == 7:
            continue
        second = k in referenced_second_scan
        x, y, theta = compose(pose, STEP) if second else pose
        recorder.feed(TruePoseMessage(t=10.0 * k + (5.0 if second else 0.0), x=x, y=y, theta=theta))
    return recorder.ground_truth(HEADER, _nodes(), reach_m=20.0)


def _particle(poses: np.ndarray, loops: list[tuple[int, int, str]]) -> ParticleSnapshot:
    nodes = tuple(
        NodeSnapshot(id=k, t=10.0 * k, pose=tuple(p), covariance=(), labels={}, label_counts={})
        for k, p in enumerate(poses)
    )
    temporal = [EdgeSnapshot(k, k + 1, "temporal") for k in range(len(poses) - 1)]
    return ParticleSnapshot(0, 1.0, nodes, tuple(temporal + [EdgeSnapshot(*e) for e in loops]))


def _moved(poses: np.ndarray, angle: float = 0.4, shift=(3.0, -2.0)) -> np.ndarray:
    """The poses under one rigid motion (the estimate's frame is not the reference's)."""
    return np.array([compose([*shift, angle], pose) for pose in poses])


def test_nodes_take_their_first_referenced_scan() -> None:
    truth = _truth({3, 12})
    assert truth.referenced.tolist() == [k != 7 for k in range(len(TRUE_NODES))]
    np.testing.assert_allclose(truth.T_node_reference[3], STEP)
    np.testing.assert_allclose(truth.T_node_reference[4], 0.0)
    # the node's own pose is recovered from the later scan's reference
    recovered = truth.node_poses[[3, 12]] - TRUE_NODES[[3, 12]]
    recovered[:, 2] = wrap_angle(recovered[:, 2])
    np.testing.assert_allclose(recovered, 0.0, atol=1e-12)
    # node 7 has none: nearest reference in time (node 6's first scan, 10 s earlier)
    np.testing.assert_allclose(truth.node_poses[7], TRUE_NODES[6])


def test_ate_compares_reference_scans_and_skips_unreferenced_nodes() -> None:
    truth = _truth({3, 12})
    estimate = _moved(TRUE_NODES)
    estimate[7, :2] += 5.0  # unreferenced: must not count
    assert reference_ate_rmse(estimate, truth) == pytest.approx(0.0, abs=1e-9)
    # a heading error at node 3 moves its referenced (second) scan, not the node itself
    estimate[3, 2] += math.radians(10.0)
    scan_error = 2 * math.sin(math.radians(5.0))  # the 1 m lever turned by 10 deg
    assert reference_scan_poses(estimate, truth).shape == (len(TRUE_NODES), 3)
    # one point off by scan_error among the referenced ones, before alignment shrinks it
    ate = reference_ate_rmse(estimate, truth)
    assert 0.01 < ate <= scan_error / math.sqrt(truth.referenced.sum()) + 1e-9


def test_a_wrong_loop_closure_disagrees_and_a_right_one_does_not() -> None:
    truth = _truth({3, 12})
    estimate = _moved(TRUE_NODES)
    # node 17 (x=0, y=6) moved 0.8 m along its heading, as a false match would: its edge
    # to node 2 is off
    estimate[17] = compose(estimate[17], [0.8, 0.0, 0.0])
    loops = [(0, 20, "metric"), (3, 12, "semantic"), (2, 17, "metric"), (1, 7, "metric")]
    check = loop_closure_check(_particle(estimate, loops), truth)
    assert check == {
        "accepted": 4,
        "metric": 3,
        "semantic": 1,
        "checked": 3,  # (1, 7): node 7 has no reference
        "disagree": 1,
        "disagree_metric": 1,
        "disagree_semantic": 0,
    }
    # just inside the tolerances: 0.45 m and 4.5 deg off agree
    estimate = _moved(TRUE_NODES)
    estimate[17] = compose(estimate[17], [0.9 * LOOP_ERROR_M, 0.0, math.radians(4.5)])
    assert loop_closure_check(_particle(estimate, loops), truth)["disagree"] == 0
    # an angle of 6 deg alone disagrees
    estimate[17] = compose(_moved(TRUE_NODES)[17], [0.0, 0.0, math.radians(6.0)])
    assert loop_closure_check(_particle(estimate, loops), truth)["disagree"] == 1


def test_without_reference_poses_only_the_counts_are_reported() -> None:
    truth = TruthRecorder().ground_truth(HEADER, _nodes(), reach_m=20.0)
    check = loop_closure_check(_particle(TRUE_NODES, [(0, 20, "metric")]), truth)
    assert check == {"accepted": 1, "metric": 1, "semantic": 0}


def test_a_measured_closure_is_checked_by_its_own_transform() -> None:
    truth = _truth({3, 12})  # node 3's and 12's reference is their second scan
    estimate = _moved(TRUE_NODES)
    estimate[17] = compose(estimate[17], [0.8, 0.0, 0.0])  # the graph pulled node 17 away
    loops = [(2, 17, "metric"), (3, 12, "semantic")]

    def measured(i: int, j: int, error=(0.0, 0.0, 0.0)) -> np.ndarray:
        return compose(between(TRUE_NODES[i], TRUE_NODES[j]), error)

    right = {(2, 17): (measured(2, 17), 0.8), (3, 12): (measured(3, 12), 0.7)}
    check = loop_closure_check(_particle(estimate, loops), truth, right)
    # the estimate disagrees at (2, 17), but what the matcher measured was right
    assert check["disagree"] == 1 and check["disagree_measured"] == 0
    # a measurement 0.6 m off along the corridor, or 6 deg off, is a false closure; a
    # reference taken at a node's second scan is carried through the node's frame
    wrong = {(2, 17): (measured(2, 17, (0.6, 0.0, 0.0)), 0.8), (3, 12): right[3, 12]}
    assert loop_closure_check(_particle(estimate, loops), truth, wrong)["disagree_measured"] == 1
    turned = {(2, 17): right[2, 17], (3, 12): (measured(3, 12, (0.0, 0.0, 0.105)), 0.7)}
    assert loop_closure_check(_particle(estimate, loops), truth, turned)["disagree_measured"] == 1
    # a closure no measurement is known for is not counted either way
    assert loop_closure_check(_particle(estimate, loops), truth, {})["disagree_measured"] == 0
