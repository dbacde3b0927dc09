"""World building: grids from CARMEN maps and from wall segments; regions; free space."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from core.errors import ConfigError
from core.tours.recipes import GridWorldSpec, VectorWorldSpec
from core.tours.simulation.world import grid_world, point_in_polygon, vector_world


def _map_dir(tmp_path: Path, sim: SimpleNamespace) -> Path:
    """A 20 x 10 cell map at 0.5 m: wall column at ix = 10, unknown column at ix = 15."""
    cells = np.zeros((20, 10), dtype=np.float32)
    cells[10, :] = 0.95
    cells[15, :] = -1.0
    (tmp_path / "map.cmf").write_bytes(sim.cmf_bytes(cells, 0.5))
    (tmp_path / "map.tag").write_text("tag:R1 polygon:0,0:10,0:10,10:0,10:\ntag:x point:1,1:\n")
    return tmp_path


def test_grid_world_threshold_unknown_and_padding(tmp_path: Path, sim: SimpleNamespace) -> None:
    directory = _map_dir(tmp_path, sim)
    world = grid_world(GridWorldSpec(name="m", map_file="map.cmf", padding_m=1.0), directory)
    assert world.occupied.shape == (24, 14)
    assert world.origin_m == (-1.0, -1.0)
    assert not world.is_free(5.25, 2.0)  # wall cell ix = 10 covers x in [5, 5.5)
    assert world.is_free(4.9, 2.0) and world.is_free(7.75, 2.0)  # unknown counts as free
    assert world.is_free(-0.9, -0.9)  # the padding is free
    assert not world.is_free(-1.1, 2.0)  # off the grid is never free
    strict = grid_world(
        GridWorldSpec(name="m", map_file="map.cmf", unknown_is_occupied=True), directory
    )
    assert not strict.is_free(7.75, 2.0)


def test_grid_world_outdoor_walls_and_tagged_regions(tmp_path: Path, sim: SimpleNamespace) -> None:
    spec = GridWorldSpec(
        name="m",
        map_file="map.cmf",
        tag_file="map.tag",
        tagged_regions={"R1": {"label": "Carrie's office", "type": "office"}},
        regions=[
            {
                "id": "yard",
                "label": "courtyard",
                "type": "courtyard",
                "outdoor": True,
                "polygon": [[6, 0], [10, 0], [10, 5], [6, 5]],
            }
        ],
        outdoor=[[[5.0, 0.0], [6.0, 0.0], [6.0, 5.0], [5.0, 5.0]]],
        walls=[(1.0, 0.0, 1.0, 5.0)],
    )
    world = grid_world(spec, _map_dir(tmp_path, sim))
    assert world.is_free(5.25, 2.0)  # the outdoor polygon cleared the wall column
    assert not world.is_free(1.0, 2.0)  # the extra wall
    office = world.region_at(2.0, 2.0)
    assert (office.id, office.label, office.type) == ("R1", "Carrie's office", "office")
    np.testing.assert_allclose(office.polygon, [(0, 0), (5, 0), (5, 5), (0, 5)])
    assert world.region_at(8.0, 1.0).outdoor
    assert world.region_at(12.0, 1.0) is None


def test_tagged_region_must_exist_as_polygon(tmp_path: Path, sim: SimpleNamespace) -> None:
    spec = GridWorldSpec(
        name="m",
        map_file="map.cmf",
        tag_file="map.tag",
        tagged_regions={"x": {"label": "x", "type": "y"}},
    )
    with pytest.raises(ConfigError, match=r"map\.tag: tagged_regions names 'x'"):
        grid_world(spec, _map_dir(tmp_path, sim))


def test_vector_world_walls_have_their_thickness(sim: SimpleNamespace) -> None:
    spec = VectorWorldSpec(
        name="room", walls=sim.ROOM_WALLS, resolution_m=0.05, wall_thickness_m=0.2
    )
    world = vector_world(spec)
    xs = np.arange(-0.5, 0.5, 0.01)
    blocked = xs[~world.free_mask(xs, np.full(xs.shape, 3.0))]
    assert blocked.min() == pytest.approx(-0.1, abs=0.05)
    assert blocked.max() == pytest.approx(0.1, abs=0.05)
    assert world.is_free(5.0, 3.0) and world.is_free(0.3, 0.3)


def test_point_in_polygon_even_odd() -> None:
    square = [(0, 0), (2, 0), (2, 2), (0, 2)]
    assert point_in_polygon((1, 1), square) and not point_in_polygon((3, 1), square)
    notch = [(0, 0), (4, 0), (4, 4), (3, 4), (3, 1), (1, 1), (1, 4), (0, 4)]
    assert not point_in_polygon((2, 3), notch) and point_in_polygon((0.5, 3), notch)
