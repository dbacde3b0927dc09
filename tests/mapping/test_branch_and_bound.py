"""Branch and bound finds the exhaustive search's optimum, ties included, scoring fewer poses."""

from __future__ import annotations

import numpy as np
import pytest

from core.mapping.branch_and_bound import Optimum, branch_and_bound
from core.mapping.match_grids import field_sums, likelihood_field, point_cells


def exhaustive(field, rows, cols, half_rc) -> Optimum:
    """Every pose of the window, the first maximum in (angle, row, col) order."""
    grid_r, grid_c = np.meshgrid(
        np.arange(-half_rc[0], half_rc[0] + 1),
        np.arange(-half_rc[1], half_rc[1] + 1),
        indexing="ij",
    )
    offsets = np.stack([grid_r.ravel(), grid_c.ravel()], axis=1)
    sums = np.stack([field_sums(field, rows[a], cols[a], offsets) for a in range(len(rows))])
    best = int(np.argmax(sums))
    angle, cell = divmod(best, len(offsets))
    row, col = divmod(cell, 2 * half_rc[1] + 1)
    return Optimum(angle, row, col, int(sums.flat[best]), sums.size)


@pytest.mark.parametrize(("seed", "max_level"), [(0, 6), (1, 3), (2, 1), (3, 0)])
def test_optimum_equals_the_exhaustive_search(seed: int, max_level: int) -> None:
    rng = np.random.default_rng(seed)
    reference = rng.uniform(-2.0, 2.0, (80, 2))
    query = reference[:50] + rng.normal(0.0, 0.02, (50, 2)) - [0.12, -0.07]
    field = likelihood_field(reference, 0.05, 0.1)
    rows, cols = point_cells(field, query, np.linspace(-0.04, 0.04, 5), np.zeros(2))
    half_rc = (6, 9)
    fast = branch_and_bound(field, rows, cols, half_rc, max_level)
    slow = exhaustive(field, rows, cols, half_rc)
    assert fast[:4] == slow[:4]
    assert fast.best_sum > 0
    if max_level >= 3:
        assert fast.evaluated < slow.evaluated


def test_a_window_scoring_zero_everywhere_picks_its_first_pose() -> None:
    field = likelihood_field(np.array([[0.0, 0.0], [0.1, 0.0]]), 0.05, 0.1)
    far = np.full((3, 20), 10_000, dtype=np.int64)  # every point far off the grid
    assert branch_and_bound(field, far, far, (4, 5), 6)[:4] == (0, 0, 0, 0)


def test_a_search_past_its_budget_stops_early_at_a_real_pose() -> None:
    rng = np.random.default_rng(4)
    reference = rng.uniform(-3.0, 3.0, (150, 2))
    query = reference[:90] + rng.normal(0.0, 0.02, (90, 2)) + [0.4, -0.3]
    field = likelihood_field(reference, 0.05, 0.1)
    rows, cols = point_cells(field, query, np.linspace(-0.1, 0.1, 9), np.zeros(2))
    half_rc = (30, 30)
    proven = branch_and_bound(field, rows, cols, half_rc, 6)
    cut = branch_and_bound(field, rows, cols, half_rc, 6, budget=proven.evaluated // 4)
    assert cut.evaluated < proven.evaluated
    # its sum is that pose's own (the exhaustive sum there), never above the optimum
    offset = np.array([[cut.row - half_rc[0], cut.col - half_rc[1]]])
    assert cut.best_sum == field_sums(field, rows[cut.angle], cols[cut.angle], offset)[0]
    assert cut.best_sum <= proven.best_sum
    assert branch_and_bound(field, rows, cols, half_rc, 6, budget=10**9) == proven


def test_a_floor_changes_no_optimum_that_reaches_it_and_cuts_a_miss_short() -> None:
    rng = np.random.default_rng(5)
    reference = rng.uniform(-3.0, 3.0, (150, 2))
    field = likelihood_field(reference, 0.05, 0.1)
    thetas, half_rc = np.linspace(-0.1, 0.1, 9), (30, 30)
    hit = reference[:90] + rng.normal(0.0, 0.02, (90, 2)) + [0.4, -0.3]
    miss = rng.uniform(-3.0, 3.0, (90, 2))  # nothing like the reference
    for query in (hit, miss):
        rows, cols = point_cells(field, query, thetas, np.zeros(2))
        proven = branch_and_bound(field, rows, cols, half_rc, 6)
        # a floor at or below the optimum: the same optimum, the same nodes scored
        for floor in (proven.best_sum, proven.best_sum // 2, 0):
            assert branch_and_bound(field, rows, cols, half_rc, 6, floor=floor) == proven
        # a floor above it: a real pose below the floor, fewer nodes scored
        cut = branch_and_bound(field, rows, cols, half_rc, 6, floor=proven.best_sum + 1)
        offset = np.array([[cut.row - half_rc[0], cut.col - half_rc[1]]])
        assert cut.best_sum == field_sums(field, rows[cut.angle], cols[cut.angle], offset)[0]
        assert cut.best_sum <= proven.best_sum
        assert cut.evaluated <= proven.evaluated
    # the miss: a floor well above its optimum stops at the roots' first expansion
    rows, cols = point_cells(field, miss, thetas, np.zeros(2))
    proven = branch_and_bound(field, rows, cols, half_rc, 6)
    early = branch_and_bound(field, rows, cols, half_rc, 6, floor=2 * proven.best_sum + 1)
    assert early.evaluated < proven.evaluated / 2
