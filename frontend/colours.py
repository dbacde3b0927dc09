"""Colours of the map: one per label (stable for a viewer's lifetime), edges, grid shades.

Labels get palette colours in the order they are first seen, so a label keeps its colour
when the vocabulary grows or the viewer switches between the semantic and baseline runs.
Colours are RGB tuples of ints 0-255 (what viser takes); ``hex_colour`` for the GUI.
"""

from __future__ import annotations

from collections.abc import Iterable
from threading import Lock

RGB = tuple[int, int, int]

# Distinct hues first, so the few labels of a tour never share a colour; none is grey,
# blue or green, which the edges use.
LABEL_PALETTE: tuple[RGB, ...] = (
    (255, 127, 14),
    (148, 103, 189),
    (23, 190, 207),
    (227, 119, 194),
    (188, 189, 34),
    (140, 86, 75),
    (255, 200, 0),
    (214, 39, 40),
    (0, 0, 128),
    (0, 128, 128),
    (255, 0, 255),
    (128, 128, 0),
    (160, 82, 45),
    (218, 112, 214),
    (189, 183, 107),
    (106, 90, 205),
)
UNLABELLED: RGB = (120, 120, 120)
EDGE_COLOURS: dict[str, RGB] = {
    "temporal": (150, 150, 150),
    "metric": (31, 119, 230),
    "semantic": (30, 170, 60),
}
EDGE_FALLBACK: RGB = (90, 90, 90)
ELLIPSE: RGB = (80, 80, 95)
TRUE_PATH: RGB = (220, 40, 40)
ROBOT: RGB = (230, 30, 30)
ROUTE: RGB = (255, 60, 160)
SELECTION: RGB = (255, 215, 0)
GRID_UNKNOWN: RGB = (205, 205, 205)
GRID_FREE: RGB = (255, 255, 255)
GRID_OCCUPIED: RGB = (0, 0, 0)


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

    def items(self) -> list[tuple[str, RGB]]:
        """(label, colour) in the order the labels were first seen."""
        with self._lock:
            return list(self._assigned.items())


def edge_colour(kind: str) -> RGB:
    """The colour of an edge kind (temporal, metric, semantic)."""
    return EDGE_COLOURS.get(kind, EDGE_FALLBACK)
