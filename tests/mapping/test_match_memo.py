"""The matcher's map memo: pyramids kept by bytes, least recently used dropped first, and
every answer equal to the pyramid computed afresh."""

from __future__ import annotations

import numpy as np
import pytest

from core.config import MatcherSettings
from core.mapping.local_maps import LocalMap, voxel_downsample
from core.mapping.match_grids import pooled_levels
from core.mapping.match_memo import MapMemo, matching_points


def _maps(count: int) -> list[LocalMap]:
    rng = np.random.default_rng(3)
    return [LocalMap(rng.uniform(-4.0, 4.0, size=(60, 2))) for _ in range(count)]


def test_a_pyramid_is_the_one_computed_afresh_and_made_once() -> None:
    config = MatcherSettings()
    memo = MapMemo(config)
    local_map = _maps(1)[0]
    first = memo.levels(local_map, 4)
    again = memo.levels(local_map, 4)
    assert again is first and memo.levels_made == 1
    assert np.array_equal(first, pooled_levels(memo.field(local_map), 4))
    assert memo.levels(local_map, 5).shape[0] == 6 and memo.levels_made == 2


def test_pyramids_are_bounded_by_bytes_and_the_least_recently_used_goes() -> None:
    config = MatcherSettings()
    maps = _maps(4)
    one = MapMemo(config).levels(maps[0], 4).nbytes
    memo = MapMemo(config, levels_bytes=int(2.5 * one))  # room for two of about this size
    memo.levels(maps[0], 4)
    memo.levels(maps[1], 4)
    memo.levels(maps[0], 4)  # used again: now the newest
    memo.levels(maps[2], 4)  # drops maps[1], the least recently used
    made = memo.levels_made
    memo.levels(maps[0], 4)
    assert memo.levels_made == made  # still kept
    memo.levels(maps[1], 4)
    assert memo.levels_made == made + 1  # dropped, made again
    kept = sum(levels.nbytes for _, levels in memo._levels.values())
    assert kept <= memo.levels_bytes and kept == memo._levels_used


def test_a_pyramid_larger_than_the_bound_is_still_answered() -> None:
    memo = MapMemo(MatcherSettings(), levels_bytes=1)
    local_map = _maps(1)[0]
    levels = memo.levels(local_map, 3)
    assert np.array_equal(levels, pooled_levels(memo.field(local_map), 3))
    assert len(memo._levels) == 1  # only the newest, whatever its size


def _growing_voxels(points: np.ndarray, config: MatcherSettings) -> np.ndarray:
    """matching_points as it was: downsample at every voxel size until few enough."""
    found, voxel_m = points, config.resolution_m
    while config.max_query_points is not None and len(found) > config.max_query_points:
        found = voxel_downsample(points, voxel_m)
        voxel_m *= 1.25
    return found


@pytest.mark.parametrize("limit", [None, 1, 40, 300, 5000])
def test_matching_points_are_the_growing_voxel_filters(limit: int | None) -> None:
    rng = np.random.default_rng(11)
    config = MatcherSettings(max_query_points=limit, min_points=1)
    for n, spread in ((10, 1.0), (800, 3.0), (3000, 12.0), (3000, 0.2)):
        points = rng.uniform(-spread, spread, size=(n, 2))
        found = matching_points(points, config)
        assert np.array_equal(found, _growing_voxels(points, config))
        assert limit is None or len(found) <= limit or len(found) == len(points) <= limit
