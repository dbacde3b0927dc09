"""The door test on a real building: the Stata Center's floor 1 occupancy grid (a survey of
the whole floor, 0.3 m cells) and its hand-drawn regions, shipped with the sample tours.

Pairs of free-space lattice nodes 4-9 m apart that see each other (the lengths of the edges
propagation tests beyond ``NAMED_PLACE_M``): a way within one region is rarely taken for a
doorway, and a way between two regions (a room and its hallway, two parts of a hallway, a
lobby and what opens off it) is taken for one more often. The clearance along the way, the
test this one replaced, took 14 % of the ways within a region for doorways.
"""

from __future__ import annotations

import numpy as np
import pytest

from core.evaluation.stata_floor import FLOORS, FloorMap, floor_map, stata_dir
from core.mapping.doorways import doorway_between
from core.tours.simulation.carmen_map import CarmenGridMap, read_carmen_map

OCCUPIED = 0.5  # P(occupied) from which a cell is a wall
FREE_BELOW = 0.25  # below this a cell is free space (as core.evaluation.stata_floor reads it)
MARGIN_M = 3.0  # walls this far around the way, as a node's local maps would hold them


@pytest.fixture(scope="module")
def floor() -> tuple[FloorMap, CarmenGridMap, np.ndarray]:
    grid = read_carmen_map(stata_dir() / FLOORS[1][0])
    # each wall cell as a laser sees it: points every 0.1 m across the cell, not one point
    # per 0.3 m cell (a local map keeps a point every 5 cm after the voxel filter)
    cells = np.argwhere(grid.occupancy >= OCCUPIED).astype(float)
    spread = np.array([(u, v) for u in (1 / 6, 1 / 2, 5 / 6) for v in (1 / 6, 1 / 2, 5 / 6)])
    walls = ((cells[:, None, :] + spread[None]) * grid.resolution_m).reshape(-1, 2)
    return floor_map(1), grid, walls


def in_sight(grid: CarmenGridMap, a_xy: np.ndarray, b_xy: np.ndarray) -> bool:
    count = int(np.hypot(*(b_xy - a_xy)) / grid.resolution_m) + 1
    cells = np.floor(np.linspace(a_xy, b_xy, count) / grid.resolution_m).astype(int)
    p = grid.occupancy[cells[:, 0], cells[:, 1]]
    return bool(np.all((p >= 0.0) & (p < FREE_BELOW)))


def test_ways_within_a_region_are_rarely_doorways_and_less_often_than_between(
    floor: tuple[FloorMap, CarmenGridMap, np.ndarray],
) -> None:
    plan, grid, walls = floor
    xy, region = plan.graph.xy_m, plan.node_region
    gaps = np.linalg.norm(xy[:, None] - xy[None], axis=2)
    first, second = np.nonzero(np.triu((gaps > 4.0) & (gaps < 9.0)))
    picked = np.random.default_rng(0).choice(len(first), size=3000, replace=False)
    doors: dict[bool, list[bool]] = {True: [], False: []}  # one region or two: verdicts
    for i, j in zip(first[picked], second[picked]):
        a_xy, b_xy = xy[i], xy[j]
        if region[i] is None or region[j] is None or not in_sight(grid, a_xy, b_xy):
            continue
        low, high = np.minimum(a_xy, b_xy) - MARGIN_M, np.maximum(a_xy, b_xy) + MARGIN_M
        near = walls[np.all((walls >= low) & (walls <= high), axis=1)]
        doors[region[i] == region[j]].append(doorway_between(near, a_xy, b_xy))
    within, between = np.mean(doors[True]), np.mean(doors[False])
    assert len(doors[True]) > 1000 and len(doors[False]) > 300
    assert within < 0.05  # measured 0.018
    assert between > 1.5 * within  # measured 0.056
