"""The ROS map_server pair round-trips, and OpenCV reads the PGM as map_server would."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from core.errors import SemanticMapsError
from core.formats.ros_map import map_yaml, pgm_bytes, read_map, read_pgm
from core.mapping.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyGrid

CELLS = np.array([[UNKNOWN, FREE, OCCUPIED], [FREE, FREE, OCCUPIED]], dtype=np.int8)


def test_grid_round_trips_through_pgm_and_yaml() -> None:
    grid = OccupancyGrid(CELLS, 0.05, (-1.5, 2.25))
    back = read_map(map_yaml(grid), pgm_bytes(grid))
    assert np.array_equal(back.cells, CELLS)
    assert back.resolution_m == 0.05 and back.origin_xy == (-1.5, 2.25)
    assert read_pgm(pgm_bytes(grid))[0].tolist() == [254, 254, 0]  # top row is the largest y


def test_yaml_has_map_servers_keys() -> None:
    text = map_yaml(OccupancyGrid(CELLS, 0.1, (3.0, -4.5)), image="floor.pgm")
    assert text.splitlines() == [
        "image: floor.pgm",
        "resolution: 0.1",
        "origin: [3.000000, -4.500000, 0.0]",
        "negate: 0",
        "occupied_thresh: 0.65",
        "free_thresh: 0.196",
    ]


def test_opencv_reads_the_pgm_with_map_servers_values(tmp_path: Path) -> None:
    path = tmp_path / "map.pgm"
    path.write_bytes(pgm_bytes(OccupancyGrid(CELLS, 0.05, (0.0, 0.0))))
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert image.dtype == np.uint8 and image.shape == CELLS.shape
    assert image.tolist() == [[254, 254, 0], [205, 254, 0]]  # flipped: row 0 is the top


def test_a_negated_map_reads_inverted() -> None:
    grid = OccupancyGrid(CELLS, 0.05, (0.0, 0.0))
    negated = map_yaml(grid).replace("negate: 0", "negate: 1")
    back = read_map(negated, pgm_bytes(grid))
    # inverted, unknown's 205 reads as 0.80 occupied: above occupied_thresh
    expected = [[OCCUPIED, OCCUPIED, FREE], [OCCUPIED, OCCUPIED, FREE]]
    assert back.cells.tolist() == expected


def test_comments_in_the_pgm_header_are_skipped() -> None:
    data = b"P5\n# made by hand\n2 1\n255\n" + bytes([0, 254])
    assert read_pgm(data).tolist() == [[0, 254]]
    with pytest.raises(SemanticMapsError, match="8-bit binary PGM"):
        read_pgm(b"P2\n2 1\n255\n0 254\n")
