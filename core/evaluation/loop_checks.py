"""The top particle's loop closures against the reference (the ``loop_closures`` metric).

A loop closure disagrees with the reference when the relative pose it leaves between its
two nodes' reference scans is off by more than what a correct scan match leaves: a few
centimetres and a degree or two on 1 cm / 1 deg LIDAR, so 0.5 m or 5 deg is wrong.
"""

from __future__ import annotations

import math

import numpy as np

from core.evaluation.ground_truth import GroundTruth
from core.evaluation.metrics import reference_scan_poses
from core.mapping.snapshot import EdgeSnapshot, ParticleSnapshot
from core.se2 import between, compose, inverse, wrap_angle

LOOP_ERROR_M = 0.5
LOOP_ERROR_RAD = math.radians(5.0)


def loop_closure_check(
    particle: ParticleSnapshot,
    truth: GroundTruth,
    measured: dict[tuple[int, int], tuple[np.ndarray, float]] | None = None,
) -> dict[str, int]:
    """Accepted loop closures by kind; with a reference, how many were checked (both nodes
    referenced) and how many disagree: the estimate's relative pose between the two
    reference scans is more than LOOP_ERROR_M / LOOP_ERROR_RAD from the reference's. With
    ``measured`` (the verifier's accepted T_old_new by pair), ``disagree_measured`` counts
    the closures whose measurement itself is that far off: false matches, as opposed to
    right ones that the rest of the graph pulls away."""
    loops = [edge for edge in particle.edges if edge.kind != "temporal"]
    report = {
        "accepted": len(loops),
        **{kind: sum(edge.kind == kind for edge in loops) for kind in ("metric", "semantic")},
    }
    if not truth.referenced.any():
        return report
    estimated = reference_scan_poses(particle.poses(), truth)
    checked = [edge for edge in loops if truth.referenced[edge.i] and truth.referenced[edge.j]]
    wrong = [edge for edge in checked if _disagrees(estimated, truth.reference_poses, edge)]
    if measured is not None:
        report["disagree_measured"] = sum(
            _measurement_disagrees(measured[edge.i, edge.j][0], truth, edge)
            for edge in checked
            if (edge.i, edge.j) in measured
        )
    return report | {
        "checked": len(checked),
        "disagree": len(wrong),
        **{
            f"disagree_{kind}": sum(e.kind == kind for e in wrong)
            for kind in ("metric", "semantic")
        },
    }


def _disagrees(estimated: np.ndarray, reference: np.ndarray, edge: EdgeSnapshot) -> bool:
    return _off(
        between(reference[edge.i], reference[edge.j]), between(estimated[edge.i], estimated[edge.j])
    )


def _measurement_disagrees(T_i_j: np.ndarray, truth: GroundTruth, edge: EdgeSnapshot) -> bool:
    """Whether a measured node-to-node pose, taken to the two reference scans, is off."""
    T_ref_i, T_ref_j = truth.T_node_reference[edge.i], truth.T_node_reference[edge.j]
    measured = compose(compose(inverse(T_ref_i), T_i_j), T_ref_j)
    reference = truth.reference_poses
    return _off(between(reference[edge.i], reference[edge.j]), measured)


def _off(expected: np.ndarray, got: np.ndarray) -> bool:
    error = between(expected, got)
    return (
        math.hypot(error[0], error[1]) > LOOP_ERROR_M or abs(wrap_angle(error[2])) > LOOP_ERROR_RAD
    )
