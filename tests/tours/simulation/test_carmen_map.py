"""The CARMEN .cmf / .tag readers, on tiny files written by the tests."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from core.errors import ConfigError
from core.tours.simulation.carmen_map import read_carmen_map, read_carmen_tags

STATA = Path("/work/shared/datasets/stata-directions")


def _cells() -> np.ndarray:
    cells = np.zeros((4, 3), dtype=np.float32)
    cells[0, :] = -1.0
    cells[3, 2] = 0.9
    cells[2, 1] = 0.25
    return cells


@pytest.mark.parametrize("header", [True, False])
def test_reads_grid_x_major_with_or_without_text_header(
    tmp_path: Path, header: bool, sim: SimpleNamespace
) -> None:
    path = tmp_path / "tiny.cmf"
    path.write_bytes(sim.cmf_bytes(_cells(), 0.1, header=header))
    gridmap = read_carmen_map(path)
    assert (gridmap.size_x, gridmap.size_y) == (4, 3)
    assert gridmap.resolution_m == 0.1
    np.testing.assert_array_equal(gridmap.occupancy, _cells())
    assert gridmap.occupancy[3, 2] == pytest.approx(0.9)


def test_truncated_grid_names_file_and_sizes(tmp_path: Path, sim: SimpleNamespace) -> None:
    path = tmp_path / "cut.cmf"
    path.write_bytes(sim.cmf_bytes(_cells(), 0.1)[:-8])
    with pytest.raises(ConfigError, match=r"cut\.cmf: byte \d+: chunk type 0x01 claims"):
        read_carmen_map(path)


def test_wrong_magic_and_missing_gridmap_are_clear_errors(tmp_path: Path) -> None:
    bad = tmp_path / "bad.cmf"
    bad.write_bytes(b"# comment\nNOTAMAPFILEATALL.....")
    with pytest.raises(ConfigError, match=r"bad\.cmf: byte 10: not a CARMEN map"):
        read_carmen_map(bad)
    empty = tmp_path / "empty.cmf"
    empty.write_bytes(b"CARMENMAPFILEv020")
    with pytest.raises(ConfigError, match=r"empty\.cmf: no GRIDMAP chunk"):
        read_carmen_map(empty)


def test_bad_grid_header_is_rejected(tmp_path: Path, sim: SimpleNamespace) -> None:
    data = bytearray(sim.cmf_bytes(_cells(), 0.1, header=False))
    grid_at = data.index(b"GRIDMAP   ") + 10
    data[grid_at : grid_at + 4] = (-4).to_bytes(4, "little", signed=True)
    path = tmp_path / "neg.cmf"
    path.write_bytes(bytes(data))
    with pytest.raises(ConfigError, match="bad GRIDMAP header: size -4 x 3"):
        read_carmen_map(path)


def test_tags_become_metres(tmp_path: Path) -> None:
    path = tmp_path / "regions.tag"
    path.write_text("tag:R1 polygon:10.0,20.0:30.0,20.0:30.0,40.0:\n\ntag:door point:5,7:\n")
    polygon, point = read_carmen_tags(path, resolution_m=0.1)
    assert (polygon.name, polygon.kind, point.name, point.kind) == (
        "R1",
        "polygon",
        "door",
        "point",
    )
    np.testing.assert_allclose(polygon.points_m, [(1.0, 2.0), (3.0, 2.0), (3.0, 4.0)])
    np.testing.assert_allclose(point.points_m, [(0.5, 0.7)])


@pytest.mark.parametrize(
    "line, reason",
    [
        ("R1 polygon:1,2:", "expected 'tag:NAME"),
        ("tag:R1 circle:1,2:", "unknown shape 'circle'"),
        ("tag:R1 polygon:1,a:2,3:", "must be 'x,y' numbers"),
        ("tag:R1 polygon:1,2,3:", "must be 'x,y' pairs"),
    ],
)
def test_malformed_tag_lines_name_the_line(tmp_path: Path, line: str, reason: str) -> None:
    path = tmp_path / "bad.tag"
    path.write_text("tag:ok point:1,1:\n" + line + "\n")
    with pytest.raises(ConfigError, match=rf"bad\.tag:2: .*{reason}"):
        read_carmen_tags(path, 0.1)


@pytest.mark.skipif(not STATA.exists(), reason="needs /work/shared stata-directions maps")
def test_real_stata_maps_have_documented_sizes_and_probabilities() -> None:
    floor8 = read_carmen_map(STATA / "floor8/direction_floor_8_full.cmf")
    floor1 = read_carmen_map(STATA / "floor1/direction_floor_1_small.cmf")
    assert (floor8.size_x, floor8.size_y, floor8.resolution_m) == (596, 945, 0.1)
    assert (floor1.size_x, floor1.size_y, floor1.resolution_m) == (446, 456, 0.3)
    for gridmap in (floor8, floor1):
        known = gridmap.occupancy[gridmap.occupancy != -1.0]
        assert known.min() >= 0.0 and known.max() <= 1.0
    regions = read_carmen_tags(STATA / "floor8/df8full_gtruth_regions.tag", 0.1)
    assert len(regions) == 26 and all(tag.kind == "polygon" for tag in regions)
