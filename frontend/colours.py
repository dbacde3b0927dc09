"""Colours of the map: one per label (stable for a viewer's lifetime), edges, grid shades.

Labels get palette colours in the order they are first seen, so a label keeps its colour
when the vocabulary grows or the viewer switches between the semantic and baseline runs.
Colours are RGB tuples of ints 0-255 (what viser takes); ``hex_colour`` for the GUI.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from threading import Lock

RGB = tuple[int, int, int]

# Label colours in the order labels are met: each is at least ``MIN_DELTA_E`` (CIE76) from
# every other label colour and from every reserved mark (robot, true path, route, selection,
# edges, "no language" grey), so two places never share a colour with each other or a mark.
LABEL_PALETTE: tuple[RGB, ...] = (
    (255, 127, 14),
    (148, 103, 189),
    (23, 190, 207),
    (188, 189, 34),
    (0, 0, 128),
    (0, 128, 128),
    (160, 82, 45),
    (255, 187, 120),
    (174, 199, 232),
    (152, 223, 138),
    (219, 219, 141),
    (0, 90, 50),
    (90, 0, 90),
    (128, 128, 0),
    (0, 200, 170),
    (255, 150, 200),
    (60, 60, 160),
    (200, 120, 255),
    (120, 0, 40),
    (0, 60, 100),
    (170, 255, 100),
)
MIN_DELTA_E = 22.0
UNLABELLED: RGB = (120, 120, 120)
EDGE_COLOURS: dict[str, RGB] = {
    "temporal": (150, 150, 150),
    "metric": (31, 119, 230),
    "semantic": (30, 170, 60),
}
EDGE_FALLBACK: RGB = (90, 90, 90)
ELLIPSE: RGB = (80, 80, 95)
TRUE_PATH: RGB = (90, 50, 20)  # dark brown: not the robot's red
ROBOT: RGB = (230, 30, 30)
ROUTE: RGB = (255, 60, 160)
SELECTION: RGB = (255, 215, 0)
GRID_UNKNOWN: RGB = (205, 205, 205)
GRID_FREE: RGB = (255, 255, 255)
GRID_OCCUPIED: RGB = (0, 0, 0)


RESERVED: dict[str, RGB] = {
    "robot": ROBOT,
    "true path": TRUE_PATH,
    "route": ROUTE,
    "selection": SELECTION,
    "no language": UNLABELLED,
    **{f"{kind} edge": colour for kind, colour in EDGE_COLOURS.items()},
}


def delta_e(a: RGB, b: RGB) -> float:
    """CIE76 colour difference of two sRGB colours (about 2.3: just noticeable)."""
    return float(math.dist(_lab(a), _lab(b)))


def _lab(rgb: RGB) -> tuple[float, float, float]:
    linear = [
        c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4
        for c in (v / 255.0 for v in rgb)
    ]
    r, g, b = linear
    xyz = (
        (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047,
        0.2126 * r + 0.7152 * g + 0.0722 * b,
        (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883,
    )
    fx, fy, fz = (v ** (1 / 3) if v > 0.008856 else 7.787 * v + 16 / 116 for v in xyz)
    return 116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)


def hex_colour(rgb: RGB) -> str:
    """'#rrggbb' for HTML and markdown."""
    return "#{:02x}{:02x}{:02x}".format(*rgb)


class LabelColours:
    """Label -> colour, assigned once in first-seen order (thread-safe)."""

    def __init__(self, palette: tuple[RGB, ...] = LABEL_PALETTE) -> None:
        self._palette = palette
        self._assigned: dict[str, RGB] = {}
        self._lock = Lock()

    def add(self, labels: Iterable[str]) -> None:
        """Give every new label the next palette colour (wrapping when it runs out)."""
        with self._lock:
            for label in labels:
                if label not in self._assigned:
                    index = len(self._assigned) % len(self._palette)
                    self._assigned[label] = self._palette[index]

    def colour(self, label: str | None) -> RGB:
        """The label's colour; grey for None (a node without language)."""
        if label is None:
            return UNLABELLED
        self.add([label])
        return self._assigned[label]

    def items(self, among: Iterable[str] | None = None) -> list[tuple[str, RGB]]:
        """(label, colour) in the order the labels were first seen; only labels ``among``
        when given (the legend lists the labels of the map on screen, not every one met)."""
        wanted = None if among is None else set(among)
        with self._lock:
            return [(k, c) for k, c in self._assigned.items() if wanted is None or k in wanted]


def edge_colour(kind: str) -> RGB:
    """The colour of an edge kind (temporal, metric, semantic)."""
    return EDGE_COLOURS.get(kind, EDGE_FALLBACK)
