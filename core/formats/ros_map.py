"""The ROS map_server pair: a binary PGM image and its YAML description, written and read.

PGM: P5, 8 bit, row 0 is the top of the map (largest y); occupied 0, free 254, unknown 205.
YAML: ``image``, ``resolution`` (m per cell), ``origin`` [x, y, yaw] of cell [0, 0] (the
bottom left), ``negate`` 0, and map_server's trinary thresholds.
"""

from __future__ import annotations

import re

import numpy as np

from core.errors import SemanticMapsError
from core.mapping.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyGrid

PIXEL = {OCCUPIED: 0, FREE: 254, UNKNOWN: 205}
OCCUPIED_THRESH, FREE_THRESH = 0.65, 0.196
PGM_HEADER = re.compile(rb"P5\s+(?:#[^\n]*\n\s*)*(\d+)\s+(\d+)\s+(\d+)\s")


def pgm_bytes(grid: OccupancyGrid) -> bytes:
    """Binary PGM (P5) of a grid, top row = largest y as map_server expects."""
    pixels = np.full(grid.cells.shape, PIXEL[UNKNOWN], dtype=np.uint8)
    pixels[grid.cells == FREE] = PIXEL[FREE]
    pixels[grid.cells == OCCUPIED] = PIXEL[OCCUPIED]
    rows, cols = grid.cells.shape[0], grid.cells.shape[1]
    return f"P5\n{cols} {rows}\n255\n".encode() + np.flipud(pixels).tobytes()


def map_yaml(grid: OccupancyGrid, image: str = "map.pgm") -> str:
    """The YAML that points map_server at ``image`` and places it in the world."""
    x0, y0 = grid.origin_xy
    return (
        f"image: {image}\nresolution: {grid.resolution_m:.6g}\n"
        f"origin: [{x0:.6f}, {y0:.6f}, 0.0]\nnegate: 0\n"
        f"occupied_thresh: {OCCUPIED_THRESH}\nfree_thresh: {FREE_THRESH}\n"
    )


def read_pgm(data: bytes) -> np.ndarray:
    """Pixels of a binary PGM (P5, 8 bit), shape (rows, cols), row 0 the image's top."""
    fields = PGM_HEADER.match(data)
    if fields is None or int(fields.group(3)) != 255:
        raise SemanticMapsError("not an 8-bit binary PGM (P5)")
    cols, rows = int(fields.group(1)), int(fields.group(2))
    return np.frombuffer(data[fields.end() :], dtype=np.uint8, count=rows * cols).reshape(
        rows, cols
    )


def read_map(yaml_text: str, pgm: bytes) -> OccupancyGrid:
    """A map_server pair back into a grid, with map_server's thresholds."""
    meta = dict(line.split(":", 1) for line in yaml_text.splitlines() if ":" in line)
    origin = [float(v) for v in meta["origin"].strip(" []").split(",")]
    occupancy = (255 - np.flipud(read_pgm(pgm)).astype(float)) / 255.0
    if int(meta["negate"]):
        occupancy = 1.0 - occupancy
    cells = np.full(occupancy.shape, UNKNOWN, dtype=np.int8)
    cells[occupancy > float(meta["occupied_thresh"])] = OCCUPIED
    cells[occupancy < float(meta["free_thresh"])] = FREE
    return OccupancyGrid(cells, float(meta["resolution"]), (origin[0], origin[1]))
