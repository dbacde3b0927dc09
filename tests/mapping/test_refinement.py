"""Sub-cell refinement of the correlative optimum, on a real ACES scan."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from core.config import EngineConfig
from core.mapping.local_maps import LocalMap, scan_points_base
from core.mapping.refinement import interpolated, reference_interpolated, refine_pose
from core.mapping.scan_matching import ScanMatcher
from core.se2 import inverse, transform_points
from core.tours.format import ScanMessage
from core.tours.io import TourReader
from core.tours.log_readers.conversion import convert_log

DATA = Path(__file__).parents[1] / "data"
MATCHER = EngineConfig().matcher.model_copy(update={"sigma_m": 0.05})


@pytest.fixture(scope="module")
def scan(tmp_path_factory: pytest.TempPathFactory) -> np.ndarray:
    out = tmp_path_factory.mktemp("aces") / "aces_head.jsonl"
    convert_log(DATA / "aces_head.clf", out)
    with TourReader(out) as reader:
        laser = reader.header.laser
        first = next(m for m in reader if isinstance(m, ScanMessage))
    mount = (laser.mount.x, laser.mount.y, laser.mount.theta)
    return scan_points_base(first.ranges_m(laser.range_max), laser.beam_angles_rad(), mount, 30)


def test_refinement_recovers_sub_cell_offsets_the_grid_cannot(scan: np.ndarray) -> None:
    """The scan seen from poses a fraction of a 5 cm cell away: the grid's optimum is off by
    up to a cell, the refined pose by millimetres."""
    matcher = ScanMatcher(MATCHER)
    reference = LocalMap(scan)
    rng = np.random.default_rng(0)
    grid_errors, refined_errors = [], []
    for _ in range(8):
        true = np.array([*rng.uniform(-0.05, 0.05, 2), rng.uniform(-0.01, 0.01)])
        query = LocalMap(transform_points(scan, inverse(true)))
        found = matcher.match(reference, query, np.zeros(3), (0.2, 0.2, 0.05))
        refined = matcher.refine(reference, query, found)
        assert refined.score == found.score
        assert np.array_equal(refined.covariance, found.covariance)
        grid_errors.append(np.hypot(*(found.pose[:2] - true[:2])))
        refined_errors.append(np.hypot(*(refined.pose[:2] - true[:2])))
        assert abs(refined.pose[2] - true[2]) < 1e-3
    assert max(grid_errors) > 0.015
    assert max(refined_errors) < 0.005 and np.mean(refined_errors) < 0.5 * np.mean(grid_errors)


def test_a_refinement_leaving_the_shift_bound_keeps_the_grid_pose(scan: np.ndarray) -> None:
    """Started 12 cm off (more than the allowed shift), the polish would travel too far: the
    start pose comes back unchanged."""
    matcher = ScanMatcher(MATCHER)
    reference = LocalMap(scan)
    field = matcher._memo.field(reference)
    start = np.array([0.12, 0.0, 0.0])
    kept = refine_pose(field, scan, start, (0.1, 0.01))
    assert np.array_equal(kept, start)
    moved = refine_pose(field, scan, start, (1.0, 0.1))
    assert np.hypot(*moved[:2]) < 0.02


def test_interpolation_is_zero_off_the_grid_and_exact_at_cell_centres(scan: np.ndarray) -> None:
    matcher = ScanMatcher(MATCHER)
    field = matcher._memo.field(LocalMap(scan))
    res = field.resolution_m
    row, col = np.argwhere(field.values == field.values.max())[0]
    centre = field.origin_xy + (np.array([col, row]) + 0.5) * res
    value, _ = interpolated(field, centre[None])
    assert value[0] == pytest.approx(field.values[row, col] / 255)
    far, gradient = interpolated(field, np.array([[1e4, 1e4]]))
    assert far[0] == 0.0 and np.all(gradient == 0.0)


def test_compiled_interpolation_is_the_numpy_reference_bit_for_bit(scan: np.ndarray) -> None:
    # the scan placed all over and past its own field (edges, corners, far outside)
    field = ScanMatcher(MATCHER)._memo.field(LocalMap(scan))
    rng = np.random.default_rng(3)
    for _ in range(30):
        pose = np.array([*rng.uniform(-3.0, 3.0, 2), rng.uniform(-np.pi, np.pi)])
        xy = np.concatenate([transform_points(scan, pose), rng.uniform(-40, 40, (50, 2))])
        for fast, slow in zip(interpolated(field, xy), reference_interpolated(field, xy)):
            assert fast.shape == slow.shape and fast.tobytes() == slow.tobytes()


def test_compiled_refinement_is_the_numpy_refinement_to_rounding(scan: np.ndarray) -> None:
    """The compiled loop sums point by point (numpy pairwise, BLAS its own way): the same
    iterates to rounding, so the same pose to a nanometre; starts inside and beyond the
    shift bound, and the scan's own pose."""
    field = ScanMatcher(MATCHER)._memo.field(LocalMap(scan))
    rng = np.random.default_rng(4)
    kept = 0
    for trial in range(40):
        start = np.array([*rng.uniform(-0.15, 0.15, 2), rng.uniform(-0.05, 0.05)])
        start = np.zeros(3) if trial == 0 else start
        shift = (0.1, 0.03)
        fast = refine_pose(field, scan, start, shift)
        slow = _numpy_refine_pose(field, scan, start, shift)
        assert np.abs(fast - slow).max() < 1e-9
        kept += bool(np.array_equal(slow, start))
    assert 0 < kept < 40  # both outcomes of the shift bound were compared


def _numpy_refine_pose(field, points, pose, max_shift):
    """refine_pose as it was written in numpy (its Jacobian and the reference reads)."""
    start = current = np.asarray(pose, dtype=float)
    best, best_value = start, -1.0
    px, py = points[:, 0], points[:, 1]
    placed = _numpy_placed
    for _ in range(10):
        value, gradient = reference_interpolated(field, placed(points, current))
        if value.mean() > best_value:
            best, best_value = current, float(value.mean())
        c, s = math.cos(current[2]), math.sin(current[2])
        jacobian = np.empty((len(points), 3))
        jacobian[:, :2] = gradient
        jacobian[:, 2] = gradient[:, 0] * (-s * px - c * py) + gradient[:, 1] * (c * px - s * py)
        hessian = jacobian.T @ jacobian
        hessian += (1e-3 * np.trace(hessian) / 3 + 1e-12) * np.eye(3)
        step = np.linalg.solve(hessian, jacobian.T @ (1.0 - value))
        if not np.all(np.isfinite(step)):
            break
        current = current + step
    if reference_interpolated(field, placed(points, current))[0].mean() > best_value:
        best = current
    offset = best - start
    if np.hypot(offset[0], offset[1]) > max_shift[0] or abs(offset[2]) > max_shift[1]:
        return start
    return best


def _numpy_placed(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return points @ np.array([[c, s], [-s, c]]) + pose[:2]
