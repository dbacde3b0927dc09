"""Search regions on one lattice: the scan matcher's grid fixed to the old node's frame.

``ScanMatcher.match`` searches a window's poses prior + (i, j) * resolution at headings
prior_theta + k * angular step. Two windows around different priors search two grids offset
by fractions of a cell, so neither's best is the other's. A ``Box`` is a region rounded onto
one grid anchored at the frame's origin (translations i * resolution, headings k * step):
the best pose of a box is then the best lattice pose in it, whatever box it is searched as
part of (``core.mapping.verification`` searches a hull of boxes once).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from core.config import MatcherSettings
from core.mapping.local_maps import LocalMap
from core.se2 import wrap_angle

_EPS = 1e-9


@dataclass(frozen=True)
class Lattice:
    """A matcher's grid fixed to the old node's frame: cell ``resolution_m``, heading
    ``step_rad``; headings are counted from ``reference_rad`` unwrapped (within pi)."""

    resolution_m: float
    step_rad: float
    reference_rad: float

    @classmethod
    def of(cls, settings: MatcherSettings, query: LocalMap, reference_rad: float) -> Lattice:
        """The grid ``ScanMatcher.match`` searches with these settings and query map."""
        step = settings.angular_step_rad or max(
            settings.min_angular_step_rad, math.atan(settings.resolution_m / query.max_range_m)
        )
        return cls(settings.resolution_m, step, reference_rad)

    def unwrap(self, theta_rad: float) -> float:
        return self.reference_rad + wrap_angle(theta_rad - self.reference_rad)

    def box(self, centre: np.ndarray, half: tuple[float, float, float]) -> Box:
        """The lattice poses within centre +- half (at least the one nearest the centre)."""
        res, theta = self.resolution_m, self.unwrap(float(centre[2]))
        spans = [
            _span(float(centre[0]), half[0], res),
            _span(float(centre[1]), half[1], res),
            _span(theta, half[2], self.step_rad),
        ]
        return Box(*(v for span in spans for v in span))

    def indices(self, pose: np.ndarray) -> tuple[int, int, float]:
        """A lattice pose's (column, row) and its heading unwrapped, rad."""
        res = self.resolution_m
        return round(pose[0] / res), round(pose[1] / res), self.unwrap(float(pose[2]))


def _span(centre: float, half: float, step: float) -> tuple[int, int]:
    """Lattice indices (low, high) within centre +- half, an odd count (symmetric about a
    lattice point, as the matcher's window is): widened by one when even."""
    low, high = math.ceil((centre - half) / step - _EPS), math.floor((centre + half) / step + _EPS)
    if high < low:
        low = high = round(centre / step)
    return low, high + (high - low) % 2


@dataclass(frozen=True)
class Box:
    """A search region on a lattice: columns x0..x1, rows y0..y1, headings a0..a1."""

    x0: int
    x1: int
    y0: int
    y1: int
    a0: int
    a1: int

    def volume(self, lattice: Lattice) -> int:
        turn = int(2 * math.pi / lattice.step_rad) + 1
        headings = min(self.a1 - self.a0 + 1, turn)
        return (self.x1 - self.x0 + 1) * (self.y1 - self.y0 + 1) * headings

    def window(self, lattice: Lattice) -> tuple[np.ndarray, tuple[float, float, float]]:
        """(prior, half-widths) that make ``ScanMatcher.match`` search this box."""
        res, step = lattice.resolution_m, lattice.step_rad
        prior = np.array([(self.x0 + self.x1) / 2 * res, (self.y0 + self.y1) / 2 * res, 0.0])
        prior[2] = wrap_angle((self.a0 + self.a1) / 2 * step)
        half_theta = min((self.a1 - self.a0) / 2 * step, math.pi)
        return prior, ((self.x1 - self.x0) / 2 * res, (self.y1 - self.y0) / 2 * res, half_theta)

    def contains(self, pose: np.ndarray, lattice: Lattice) -> bool:
        """Whether a lattice pose (another box's result) is one of this box's poses."""
        col, row, theta = lattice.indices(pose)
        if not (self.x0 <= col <= self.x1 and self.y0 <= row <= self.y1):
            return False
        step = lattice.step_rad
        low, high = (self.a0 - 0.5) * step, (self.a1 + 0.5) * step
        return any(low <= theta + turn <= high for turn in (-2 * math.pi, 0.0, 2 * math.pi))

    @staticmethod
    def hull(boxes: Sequence[Box]) -> Box:
        def lowest_even(low: int, high: int) -> tuple[int, int]:
            return low, high + (high - low) % 2

        xs = lowest_even(min(b.x0 for b in boxes), max(b.x1 for b in boxes))
        ys = lowest_even(min(b.y0 for b in boxes), max(b.y1 for b in boxes))
        angles = lowest_even(min(b.a0 for b in boxes), max(b.a1 for b in boxes))
        return Box(*xs, *ys, *angles)
