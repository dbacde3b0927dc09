"""Doorways: where the straight way between two nodes leaves the open space it starts in.

A room ends at its walls; its door is a short gap in one of them. So the test reads walls,
not clearance: a wall is a straight run of laser points at least ``WALL_M`` long, which may
have gaps up to ``DOOR_M`` along it (a door, a double door, a stretch the laser missed).
The way a–b passes a doorway when it crosses a wall through its points, or through one of
its gaps that is short, as a door is: the free space along the wall just past it, on both
sides, is wider than the gap (``WIDENING``), where a room or a hallway opens up. The two
ends then lie on two sides of a wall, in two places. A hallway that narrows in a step has
the same gap between the step's ends, but past it the narrow part runs on as wide as the
gap: that is the mouth of a narrower hallway, not a door. Nor is a wall within ``PAST_M``
of an end: that end stands at the wall, not past it.

What the clearance along the way (the distance to the nearest point) takes for doors is not
a wall across the way: a hallway that narrows keeps its walls along the way, a pillar or a
sofa the way grazes in a lobby is shorter than a wall, and a way near one wall of a hallway
is close to it all along. An opening wider than ``DOOR_M`` (a lobby open to a hallway, an
open-plan floor) is not a doorway either: nothing in the points marks where one place ends.

Walls are found with the probabilistic Hough transform (OpenCV's, deterministic: it seeds
its own generator) over the points on a ``RESOLUTION_M`` grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

WALL_M = 2.0  # shortest wall: longer than furniture and pillars, shorter than a room's side
DOOR_M = 2.0  # widest gap a wall keeps along it: a double door
RESOLUTION_M = 0.1  # the grid the walls are found on
# a wall's points: one in every other cell of its length at least (a wall the laser saw)
WALL_FILL = 0.5
WIDENING = 1.5  # past a door, along its wall, the free space is this much wider than it
PAST_M = 0.5  # how far past a wall's face to look for that: more than a wall is thick


def doorway_between(walls_xy: np.ndarray, a_xy: np.ndarray, b_xy: np.ndarray) -> bool:
    """Whether the straight way from ``a_xy`` to ``b_xy`` (world m) crosses a wall of the
    laser points ``walls_xy (m, 2)`` (world m), through it or through a doorway in it."""
    segments = wall_segments(walls_xy)
    crossed = segments[crossings(segments, a_xy, b_xy)]
    if not len(crossed):
        return False
    grid = Occupancy.of(walls_xy)
    return any(grid.door_at(segment, a_xy, b_xy) for segment in crossed)


@dataclass(frozen=True)
class Occupancy:
    """The cells (``RESOLUTION_M``) within one cell of a laser point: ``occupied[row, col]``,
    cell (0, 0) at ``origin`` (world m). Cells outside the grid hold nothing."""

    origin: np.ndarray
    occupied: np.ndarray

    @staticmethod
    def of(walls_xy: np.ndarray) -> Occupancy:
        origin, image = _image(walls_xy)
        dilated = cv2.dilate(image, np.ones((3, 3), np.uint8))
        return Occupancy(origin, dilated > 0)

    def free_run_m(self, xy: np.ndarray, direction: np.ndarray, cap_m: float) -> float:
        """How far (m, at most ``cap_m``) from ``xy`` along the unit ``direction`` the
        cells stay free."""
        steps = np.arange(0.0, cap_m, RESOLUTION_M / 2)
        cells = np.floor((xy + steps[:, None] * direction - self.origin) / RESOLUTION_M)
        col, row = cells.astype(np.int64).T
        rows, cols = self.occupied.shape
        inside = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
        hit = np.zeros(len(steps), dtype=bool)
        hit[inside] = self.occupied[row[inside], col[inside]]
        return float(steps[np.argmax(hit)]) if hit.any() else cap_m

    def width_m(self, xy: np.ndarray, along: np.ndarray) -> float:
        """The free space's width (m) through ``xy`` along the unit ``along``, each way at
        most ``DOOR_M`` (a door is narrower than that, the room past it wider)."""
        return self.free_run_m(xy, along, DOOR_M) + self.free_run_m(xy, -along, DOOR_M)

    def door_at(self, segment: np.ndarray, a_xy: np.ndarray, b_xy: np.ndarray) -> bool:
        """Whether the way a–b, crossing the wall ``segment (4,)`` farther than ``PAST_M``
        from both ends, goes through its points or through a gap the free space widens
        past on both sides (module text)."""
        p, q = segment[:2], segment[2:]
        along = (q - p) / np.hypot(*(q - p))
        normal = np.array([-along[1], along[0]])
        way = b_xy - a_xy
        # where the way meets the wall: a + t (b - a) = p + s (q - p)
        t = _cross(p - a_xy, q - p) / _cross(way, q - p)
        if min(t, 1.0 - t) * np.hypot(*way) < PAST_M:
            return False  # an end stands at the wall (its pose is known to decimetres)
        at = a_xy + t * way
        gap = self.width_m(at, along)
        sides = [self.width_m(at + side * PAST_M * normal, along) for side in (1.0, -1.0)]
        return gap == 0.0 or min(sides) >= WIDENING * gap


def wall_segments(walls_xy: np.ndarray) -> np.ndarray:
    """The walls among the points ``walls_xy (m, 2)``: segments (k, 4) as x0, y0, x1, y1
    (world m), each at least ``WALL_M`` long, gaps up to ``DOOR_M`` bridged along it."""
    if not len(walls_xy):
        return np.zeros((0, 4))
    origin, image = _image(walls_xy)
    found = cv2.HoughLinesP(
        image,
        rho=1,
        theta=np.pi / 180,
        threshold=int(WALL_FILL * WALL_M / RESOLUTION_M),
        minLineLength=WALL_M / RESOLUTION_M,
        maxLineGap=DOOR_M / RESOLUTION_M,
    )
    if found is None:
        return np.zeros((0, 4))
    # a cell's centre, not its corner, is where its points are
    cell_xy = found.reshape(-1, 4).astype(float) + 0.5
    return np.asarray(cell_xy * RESOLUTION_M + np.tile(origin, 2), dtype=float)


def _image(walls_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The points ``walls_xy (m, 2)`` (m > 0) on a grid of ``RESOLUTION_M``: its origin
    (world m, cell (0, 0)'s corner) and a uint8 image, 255 where a point lies."""
    origin = walls_xy.min(axis=0) - RESOLUTION_M
    cols, rows = np.ceil((walls_xy.max(axis=0) - origin) / RESOLUTION_M).astype(int) + 2
    image = np.zeros((rows, cols), dtype=np.uint8)
    cells = np.floor((walls_xy - origin) / RESOLUTION_M).astype(np.int64)
    image[cells[:, 1], cells[:, 0]] = 255
    return origin, image


def crossings(segments: np.ndarray, a_xy: np.ndarray, b_xy: np.ndarray) -> np.ndarray:
    """Per segment of ``segments (k, 4)`` (x0, y0, x1, y1), whether the segment a–b crosses
    it (bool (k,)): their ends lie strictly on two sides of each other."""
    p, q = segments[:, :2], segments[:, 2:]
    p_side, q_side = _side(a_xy, b_xy, p), _side(a_xy, b_xy, q)
    a_side = _side(p, q, np.broadcast_to(a_xy, p.shape))
    b_side = _side(p, q, np.broadcast_to(b_xy, p.shape))
    return np.asarray((p_side * q_side < 0) & (a_side * b_side < 0), dtype=bool)


def _cross(u: np.ndarray, v: np.ndarray) -> float:
    return float(u[0] * v[1] - u[1] * v[0])


def _side(u: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The sign of the cross product (v − u) × (w − u), rows of w: which side of the line
    u→v each point w lies on (+1 left, −1 right, 0 on it)."""
    uv, uw = v - u, w - u
    return np.sign(uv[..., 0] * uw[..., 1] - uv[..., 1] * uw[..., 0])
