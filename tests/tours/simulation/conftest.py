"""Small hand-made worlds, maps and recipes for the simulator tests (all in tmp_path)."""

from __future__ import annotations

import json
import struct
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

ROOM_WALLS = [
    (0.0, 0.0, 10.0, 0.0),
    (10.0, 0.0, 10.0, 6.0),
    (10.0, 6.0, 0.0, 6.0),
    (0.0, 6.0, 0.0, 0.0),
]
# A 40 x 30 m ring corridor, 4 m wide: one lap of its centre line is 124 m.
RING_WALLS = [
    (0, 0, 40, 0),
    (40, 0, 40, 30),
    (40, 30, 0, 30),
    (0, 30, 0, 0),
    (4, 4, 36, 4),
    (36, 4, 36, 26),
    (36, 26, 4, 26),
    (4, 26, 4, 4),
]
RING_LAP = [(2, 2), (38, 2), (38, 28), (2, 28), (2, 2)]


def cmf_bytes(cells: np.ndarray, resolution_m: float, header: bool = True) -> bytes:
    """A CARMEN map file holding ``cells[ix, iy]`` (float32) after a CREATOR chunk."""
    text = b"#####\n# CARMEN map file\n# Resolution : test\n#####\n" if header else b""
    creator = b"CREATOR   " + b"tests".ljust(10) + struct.pack("<q", 0) + b" " * 80
    chunk = struct.pack("<Bi", 0x20, len(creator)) + creator
    grid = struct.pack("<iif", cells.shape[0], cells.shape[1], resolution_m)
    grid += cells.astype("<f4").tobytes()  # row-major [ix, iy]: x-major as CARMEN
    gridmap = b"GRIDMAP   " + grid
    return text + b"CARMENMAPFILEv020" + chunk + struct.pack("<Bi", 0x01, len(gridmap)) + gridmap


def write_json(path: Path, data: object) -> Path:
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def write_recipe(
    directory: Path, walls: list, waypoints: list, entries: list | None = None, **recipe: object
) -> Path:
    """World, route, narration and recipe files in ``directory``; returns the recipe path."""
    write_json(
        directory / "world.json",
        {
            "kind": "vector",
            "name": "test",
            "walls": walls,
            "resolution_m": 0.05,
            "regions": [
                {
                    "id": "start",
                    "label": "the start",
                    "type": "lobby",
                    "polygon": [[0, 0], [4, 0], [4, 4], [0, 4]],
                }
            ],
        },
    )
    write_json(directory / "route.json", {"waypoints": waypoints})
    write_json(directory / "narration.json", {"entries": entries or []})
    body = {
        "kind": "simulated",
        "name": "test-tour",
        "description": "a test",
        "mirrors": "none",
        "world": "world.json",
        "route": "route.json",
        "narration": "narration.json",
    }
    body.update(recipe)
    return write_json(directory / "recipe.json", body)


@pytest.fixture
def sim() -> SimpleNamespace:
    """The helpers and constants above (test modules cannot import conftest directly)."""
    return SimpleNamespace(
        cmf_bytes=cmf_bytes,
        write_json=write_json,
        write_recipe=write_recipe,
        ROOM_WALLS=ROOM_WALLS,
        RING_WALLS=RING_WALLS,
        RING_LAP=RING_LAP,
    )


@pytest.fixture
def ring_recipe(tmp_path: Path) -> Path:
    entries = [
        {
            "at_waypoint": 0,
            "text": "this is the lobby",
            "meaning": {"kind": "egocentric", "figure_region": "start"},
        },
        {"at_waypoint": 2, "text": "this is the far corner"},
    ]
    return write_recipe(
        tmp_path, RING_WALLS, RING_LAP, entries, seed=3, laser={"beam_count": 90, "rate_hz": 5.0}
    )
