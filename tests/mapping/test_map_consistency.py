"""The free-space check's compiled count against the numpy expressions it replaces."""

from __future__ import annotations

import numpy as np
import pytest

from core.mapping.local_maps import LocalMap
from core.mapping.map_consistency import SeenSpace, seen_space, violation_share
from core.se2 import inverse, transform_points


def numpy_counts(space: SeenSpace, points: np.ndarray, clearance_m: float) -> tuple[int, int]:
    """The count as numpy computed it before it was compiled."""
    cells = np.floor((points - space.origin_xy) / space.resolution_m).astype(np.int64)
    rows, cols = space.free.shape
    inside = (cells[:, 0] >= 0) & (cells[:, 0] < cols) & (cells[:, 1] >= 0) & (cells[:, 1] < rows)
    cells = cells[inside]
    seen = space.free[cells[:, 1], cells[:, 0]] > 0
    far = space.distance_m[cells[:, 1], cells[:, 0]] > clearance_m
    return int(np.count_nonzero(seen & far)), int(np.count_nonzero(seen))


def numpy_share(a: SeenSpace, b: SeenSpace, map_a, map_b, T_a_b, clearance_m: float) -> float:
    shares = []
    for space, points in (
        (a, transform_points(map_b.points_node, T_a_b)),
        (b, transform_points(map_a.points_node, inverse(T_a_b))),
    ):
        bad, seen = numpy_counts(space, points, clearance_m)
        shares.append(bad / seen if seen else 0.0)
    return max(shares)


def room(rng: np.random.Generator, n: int) -> LocalMap:
    """Walls of a box around the origin, a few centimetres of noise, ``n`` points."""
    half = rng.uniform(2.0, 8.0, size=2)
    t = rng.uniform(-1.0, 1.0, size=n)
    side = rng.integers(0, 4, size=n)
    x = np.where(side < 2, t * half[0], np.where(side == 2, -half[0], half[0]))
    y = np.where(side < 2, np.where(side == 0, -half[1], half[1]), t * half[1])
    return LocalMap(np.column_stack([x, y]) + rng.normal(0.0, 0.03, size=(n, 2)))


def test_shares_are_numpy_s_to_the_bit_on_random_rooms_and_poses() -> None:
    rng = np.random.default_rng(7)
    compared = 0
    for _ in range(40):
        a, b = room(rng, int(rng.integers(50, 900))), room(rng, int(rng.integers(50, 900)))
        spaces = seen_space(a), seen_space(b)
        for _ in range(25):
            T = np.array([*rng.normal(0.0, 1.5, size=2), rng.uniform(-np.pi, np.pi)])
            for clearance in (0.3, 0.1, 0.25):
                expected = numpy_share(*spaces, a, b, T, clearance)
                assert violation_share(*spaces, a, b, T, clearance) == expected
                compared += expected > 0.0
    assert compared > 500  # most placements put some points in the other's free space


@pytest.mark.parametrize("n", [1, 2, 3, 7, 64])
def test_counts_are_numpy_s_for_few_points_on_cell_edges_and_at_the_clearance(n: int) -> None:
    """Points on cell boundaries (multiples of the resolution) and distances of exactly
    float32(clearance) (numpy compares float32 with a Python float in float32)."""
    rng = np.random.default_rng(n)
    space = seen_space(room(rng, 400))
    exact = np.unique(space.distance_m)
    clearances = [float(v) for v in exact[(exact > 0.05) & (exact < 1.0)][:6]]
    assert clearances  # the distance grid holds values a clearance can equal
    for _ in range(200):
        points = rng.integers(-60, 60, size=(n, 2)) * 0.1 + rng.choice([0.0, 1e-12], (n, 2))
        T = np.array([*rng.integers(-5, 5, size=2) * 0.1, rng.choice([0.0, 0.5, -2.0])])
        for clearance in [0.3, *clearances]:
            placed = transform_points(points, T)
            assert space.placed_violations(points, T, clearance) == numpy_counts(
                space, placed, clearance
            )
            assert space.violations(placed, clearance) == numpy_counts(space, placed, clearance)
