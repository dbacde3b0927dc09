"""Names of labelled regions on the map: one per group of nearby same-label regions, placed
above their pies and moved apart where two would overlap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import viser

from core.mapping.snapshot import ParticleSnapshot
from core.mapping.topology import Region, labelled_regions

REGION_GAP_M = 8.0  # regions of one label with nodes closer than this get one name
REGION_LABEL_Y_M = 3.2  # region names sit above their pies


@dataclass(frozen=True)
class RegionName:
    """Where the screen names a place: one name over nearby regions of one label."""

    label: str
    xy: tuple[float, float]  # mean position of the regions' nodes (m)
    regions: tuple[Region, ...]


def region_names(particle: ParticleSnapshot) -> list[RegionName]:
    """Display layout over ``labelled_regions``: one name per group of same-label regions
    whose nodes come within ``REGION_GAP_M`` of each other, ordered by their first node.

    ``labelled_regions`` splits a room until the graph joins its parts (two passes through
    it, no edge between them yet); named per region, the screen would show the same name
    twice a few metres apart.
    """
    positions_xy = particle.poses()[:, :2]
    groups: list[list[Region]] = []
    for region in labelled_regions(particle):
        near = [g for g in groups if g[0].label == region.label and _near(g, region, positions_xy)]
        groups = [g for g in groups if not any(g is other for other in near)]
        groups.append([r for g in near for r in g] + [region])
    groups.sort(key=lambda g: min(r.nodes[0] for r in g))
    names = []
    for group in groups:
        xy = positions_xy[[k for r in group for k in r.nodes]].mean(axis=0)
        names.append(RegionName(group[0].label, (float(xy[0]), float(xy[1])), tuple(group)))
    return names


def _near(group: list[Region], region: Region, positions_xy: np.ndarray) -> bool:
    a = positions_xy[[k for r in group for k in r.nodes]]
    b = positions_xy[list(region.nodes)]
    return bool((np.linalg.norm(a[:, None] - b[None], axis=2) < REGION_GAP_M).any())


LABEL_CHAR_M, LABEL_LINE_M = 0.55, 1.3  # rough size of a name's box on a typical map view


def spread_labels(
    names: list[tuple[str, tuple[float, float]]], max_steps: int = 8
) -> list[tuple[float, float]]:
    """Positions for names that do not overlap where feasible: in order, each name whose box
    (``LABEL_CHAR_M`` per character by ``LABEL_LINE_M``) meets a placed one moves up a line,
    up to ``max_steps`` lines."""
    placed: list[tuple[float, float, float]] = []  # x, y, half width
    spots = []
    for text, (x, y) in names:
        half = 0.5 * LABEL_CHAR_M * max(len(text), 1)
        for _ in range(max_steps):
            if not any(
                abs(x - px) < half + ph and abs(y - py) < LABEL_LINE_M for px, py, ph in placed
            ):
                break
            y += LABEL_LINE_M
        placed.append((x, y, half))
        spots.append((x, y))
    return spots


class RegionLabelLayer:
    """Screen-space region names above their nodes, one per ``region_names`` entry."""

    def __init__(self, scene: viser.SceneApi, root: str = "/map") -> None:
        self.scene, self.root = scene, root
        self.handles: dict[str, viser.LabelHandle] = {}
        self._placed: dict[str, tuple[str, tuple[float, float, float]]] = {}
        self._serial = 0

    def update(self, particle: ParticleSnapshot) -> None:
        """Name the particle's regions (``region_names``); move or drop the old names."""
        wanted: dict[str, tuple[str, tuple[float, float, float]]] = {}
        names = region_names(particle)
        spots = spread_labels([(n.label, (n.xy[0], n.xy[1] + REGION_LABEL_Y_M)) for n in names])
        for name, (x, y) in zip(names, spots):
            count = sum(1 for key in wanted if wanted[key][0] == name.label)
            wanted[f"{name.label}#{count}"] = (name.label, (x, y, 1.0))
        for key, (text, position) in wanted.items():
            if self._placed.get(key) == (text, position):
                continue
            if key in self.handles:
                self.handles[key].position = position
            else:
                self._serial += 1
                self.handles[key] = self.scene.add_label(
                    f"{self.root}/regions/{self._serial}",
                    text,
                    position=position,
                    anchor="bottom-center",
                    font_screen_scale=1.2,
                )
            self._placed[key] = (text, position)
        for key in set(self.handles) - set(wanted):
            self.handles.pop(key).remove()
            self._placed.pop(key, None)
