"""Local maps: projection of scans into the node frame, downsampling, rasterization."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from core.errors import SemanticMapsError
from core.mapping.local_maps import (
    LocalMap,
    LocalMapError,
    beam_directions,
    beam_returns_base,
    build_local_map,
    rasterize_points,
    scan_points_base,
    voxel_downsample,
)
from core.se2 import transform_points

BEAMS_RAD = np.radians(np.arange(-90.0, 91.0, 1.0))


def test_a_beam_lands_through_mount_and_node_pose() -> None:
    ranges = np.full(3, np.nan)
    ranges[1] = 2.0  # the straight-ahead beam
    local_map = build_local_map(
        [(ranges, (1.0, 0.0, math.pi / 2))],
        np.array([-0.1, 0.0, 0.1]),
        T_base_laser=(0.1, 0.0, 0.0),
        max_range_m=10.0,
    )
    assert local_map.points_node.shape == (1, 2)
    # laser 0.1 m ahead of the base, base at (1, 0) facing +y: the return is at (1, 2.1)
    assert local_map.points_node[0] == pytest.approx([1.0, 2.1], abs=0.026)


def test_missing_short_and_far_returns_are_dropped() -> None:
    ranges = np.array([np.nan, 0.0, 5.0, 30.0, 29.9])
    angles = np.zeros(5)
    local_map = build_local_map(
        [(ranges, (0.0, 0.0, 0.0))], angles, (0.0, 0.0, 0.0), max_range_m=30.0, voxel_m=0.01
    )
    assert sorted(np.round(local_map.points_node[:, 0], 1)) == [5.0, 29.9]


def test_returns_are_the_floats_of_the_per_scan_numpy_formula() -> None:
    # what scan_points_base computed before the beams' directions were kept per laser
    rng = np.random.default_rng(2)
    angles = -2.0 + 0.0061 * np.arange(683)
    directions = beam_directions(angles)
    for _ in range(50):
        ranges = rng.uniform(-1.0, 35.0, 683)
        ranges[rng.random(683) < 0.2] = np.nan
        valid = np.isfinite(ranges) & (ranges > 0.0) & (ranges < 30.0)
        r, a = ranges[valid], angles[valid]
        before = transform_points(np.stack([r * np.cos(a), r * np.sin(a)], axis=1), (0.1, 0, 0.2))
        after = beam_returns_base(ranges, directions, (0.1, 0.0, 0.2), 30.0)
        assert after.tobytes() == before.tobytes()
        assert scan_points_base(ranges, angles, (0.1, 0.0, 0.2), 30.0).tobytes() == before.tobytes()


def test_many_scans_of_one_wall_stay_one_voxel_thick() -> None:
    # a wall at x = 3 seen from 20 poses along y; 181 beams each
    scans = []
    for y in np.linspace(-1.0, 1.0, 20):
        ranges = np.where(np.abs(BEAMS_RAD) < 1.2, (3.0) / np.cos(BEAMS_RAD), np.nan)
        scans.append((ranges, (0.0, y, 0.0)))
    local_map = build_local_map(scans, BEAMS_RAD, (0.0, 0.0, 0.0), max_range_m=20.0)
    assert np.abs(local_map.points_node[:, 0] - 3.0).max() < 0.05
    span_m = np.ptp(local_map.points_node[:, 1])
    assert len(local_map) <= span_m / 0.05 + 2 < 20 * 181 / 10


def test_voxel_downsample_keeps_one_centroid_per_voxel() -> None:
    points = np.array([[0.01, 0.01], [0.03, 0.03], [0.12, 0.01]])
    assert voxel_downsample(points, 0.05) == pytest.approx(np.array([[0.02, 0.02], [0.12, 0.01]]))


def test_mismatched_beams_and_bad_parameters_raise_project_errors() -> None:
    with pytest.raises(LocalMapError, match="3 ranges but 181 beam angles"):
        build_local_map([(np.ones(3), (0.0, 0.0, 0.0))], BEAMS_RAD, (0, 0, 0), 10.0)
    with pytest.raises(SemanticMapsError):
        build_local_map([], BEAMS_RAD, (0, 0, 0), max_range_m=0.0)
    with pytest.raises(SemanticMapsError):
        LocalMap(np.zeros((4, 3)))


def test_local_map_is_immutable_and_may_be_empty() -> None:
    local_map = build_local_map([(np.full(181, np.nan), (0, 0, 0))], BEAMS_RAD, (0, 0, 0), 10.0)
    assert len(local_map) == 0 and local_map.max_range_m == 0.0
    full = LocalMap(np.array([[1.0, 0.0], [0.0, -2.0]]))
    assert full.max_range_m == pytest.approx(2.0)
    with pytest.raises(ValueError):
        full.points_node[0, 0] = 5.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        full.points_node = np.zeros((0, 2))  # type: ignore[misc]


def test_occupied_grid_marks_exactly_the_cells_of_the_points() -> None:
    points = np.array([[0.0, 0.0], [1.0, 0.5], [1.02, 0.51], [-0.5, 2.0]])
    grid, origin_xy = LocalMap(points).occupied_grid(0.1, margin_m=0.3)
    assert grid.dtype == np.uint8 and origin_xy == pytest.approx([-0.8, -0.3])
    cells = np.floor((points - origin_xy) / 0.1).astype(int)
    assert all(grid[row, col] == 1 for col, row in cells)
    assert grid.sum() == len({(col, row) for col, row in cells}) == 3
    rows, cols = grid.shape  # the box spans 2.1 m (x) by 2.6 m (y) with its margins
    assert 2.6 - 1e-9 <= rows * 0.1 < 2.6 + 0.1 + 1e-9
    assert 2.1 - 1e-9 <= cols * 0.1 < 2.1 + 0.1 + 1e-9


def test_rasterize_rejects_bad_resolution_and_handles_no_points() -> None:
    with pytest.raises(LocalMapError):
        rasterize_points(np.zeros((1, 2)), 0.0)
    grid, origin_xy = rasterize_points(np.zeros((0, 2)), 0.05)
    assert grid.shape == (1, 1) and grid.sum() == 0 and origin_xy == pytest.approx([0, 0])


def test_transformed_points_follow_the_node_pose() -> None:
    local_map = LocalMap(np.array([[1.0, 0.0]]))
    assert local_map.transformed((2.0, 0.0, math.pi))[0] == pytest.approx([1.0, 0.0])
