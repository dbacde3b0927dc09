"""A doorway is a wall across the way, through its points or through a gap in them: not a
narrowing of the free space along it (``core.mapping.doorways``).

The synthetic maps are walls of laser points every 5 cm, as a local map holds them after the
voxel filter; the real one is the Stata Center's floor 1 occupancy grid with its hand-drawn
regions (``core.evaluation.stata_floor``).
"""

from __future__ import annotations

import numpy as np
import pytest

from core.mapping.doorways import (
    DOOR_M,
    WALL_M,
    crossings,
    doorway_between,
    wall_segments,
)

STEP_M = 0.05


def wall(a: tuple[float, float], b: tuple[float, float]) -> np.ndarray:
    count = int(np.hypot(b[0] - a[0], b[1] - a[1]) / STEP_M) + 1
    return np.linspace(a, b, count)


def walls_along(*corners: tuple[float, float]) -> np.ndarray:
    """The walls from each corner to the next, in order."""
    return np.vstack([wall(a, b) for a, b in zip(corners, corners[1:])])


def xy(x: float, y: float) -> np.ndarray:
    return np.array([x, y])


def room_with_door(door_m: float) -> np.ndarray:
    """A 10 m room (x 0-10, y 0-10) whose east wall has a door ``door_m`` wide centred at
    y = 5, onto a 3 m hallway (x 10-13) running north-south."""
    half = door_m / 2
    return np.vstack(
        [
            wall((0, 0), (10, 0)),
            wall((0, 10), (10, 10)),
            wall((0, 0), (0, 10)),
            wall((10, -5), (10, 5 - half)),
            wall((10, 5 + half), (10, 15)),
            wall((13, -5), (13, 15)),
        ]
    )


@pytest.mark.parametrize("door_m", [0.9, 1.8])
def test_a_way_through_a_room_s_door_passes_a_doorway(door_m: float) -> None:
    walls = room_with_door(door_m)
    assert doorway_between(walls, xy(6.0, 5.0), xy(11.5, 5.2))
    assert doorway_between(walls, xy(7.0, 3.0), xy(11.5, 8.0))  # across it at a slant


def test_ways_within_the_room_or_along_the_hallway_pass_none() -> None:
    walls = room_with_door(0.9)
    assert not doorway_between(walls, xy(6.0, 5.0), xy(1.5, 9.0))
    assert not doorway_between(walls, xy(11.5, -3.0), xy(11.5, 12.0))  # past the door
    assert not doorway_between(walls, xy(10.2, -3.0), xy(10.2, 4.0))  # a hand's width off a wall


def test_a_way_through_a_wall_leaves_the_place() -> None:
    assert doorway_between(room_with_door(0.9), xy(11.5, 1.0), xy(7.0, 2.0))


def test_an_end_standing_at_a_wall_is_not_past_it() -> None:
    walls = room_with_door(0.9)
    assert not doorway_between(walls, xy(6.0, 2.0), xy(10.3, 3.0))  # 0.3 m past its face
    assert doorway_between(walls, xy(6.0, 2.0), xy(10.8, 3.0))


def test_a_hallway_that_narrows_is_one_place() -> None:
    # 4 m wide for 6 m, then 1.4 m wide for 5 m, then 4 m again: the clearance along its
    # middle falls from 2 m to 0.7 m and back, but its walls run along the way
    walls = np.vstack(
        [
            walls_along((0, 0), (6, 0), (6, 1.3), (11, 1.3), (11, 0), (17, 0)),
            walls_along((0, 4), (6, 4), (6, 2.7), (11, 2.7), (11, 4), (17, 4)),
        ]
    )
    assert not doorway_between(walls, xy(2.0, 2.0), xy(15.0, 2.0))
    assert not doorway_between(walls, xy(2.0, 3.0), xy(8.0, 2.0))


def test_furniture_in_a_lobby_is_not_a_wall() -> None:
    # a 12 m lobby with a 1.2 m table and a 0.4 m pillar on the way across it
    lobby = np.vstack(
        [
            wall((0, 0), (12, 0)),
            wall((0, 12), (12, 12)),
            wall((0, 0), (0, 12)),
            wall((12, 0), (12, 12)),
        ]
    )
    table = np.vstack([wall((5, 5.6), (6.2, 5.6)), wall((5, 6.4), (6.2, 6.4))])
    pillar = np.vstack([wall((8, 5.8), (8.4, 5.8)), wall((8, 6.2), (8.4, 6.2))])
    walls = np.vstack([lobby, table, pillar])
    assert not doorway_between(walls, xy(2.0, 6.0), xy(10.5, 6.0))
    assert doorway_between(walls, xy(2.0, 6.0), xy(13.0, 6.0))  # out through its wall


def test_an_opening_wider_than_a_door_is_no_doorway() -> None:
    walls = room_with_door(2 * DOOR_M)
    assert not doorway_between(walls, xy(6.0, 5.0), xy(11.5, 5.2))


def test_open_ground_has_no_walls() -> None:
    assert not doorway_between(np.zeros((0, 2)), xy(0.0, 0.0), xy(8.0, 0.0))
    scattered = np.random.default_rng(0).uniform(-5, 15, size=(60, 2))  # shrubs, posts
    assert len(wall_segments(scattered)) == 0


def test_walls_are_the_long_straight_runs_of_points_gaps_bridged() -> None:
    segments = wall_segments(room_with_door(0.9))
    lengths = np.hypot(segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1])
    assert len(segments) and np.all(lengths >= WALL_M - 0.1)
    east = segments[np.all(np.abs(segments[:, [0, 2]] - 10.0) < 0.15, axis=1)]
    assert len(east) and np.abs(east[:, 3] - east[:, 1]).max() > 15.0  # bridged the door


def test_crossings_need_both_ends_strictly_on_two_sides() -> None:
    segments = np.array([[0.0, -1.0, 0.0, 1.0], [2.0, -1.0, 2.0, 1.0], [-1.0, 0.0, 1.0, 0.0]])
    crossed = crossings(segments, xy(-1.0, 0.5), xy(1.0, 0.5))
    np.testing.assert_array_equal(crossed, [True, False, False])  # ends short; parallel
