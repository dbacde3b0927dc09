"""A log whose scans change beam layout line by line converts, reads back and replays.

``csail_subscans.clf.gz`` is 160 real MIT CSAIL sweeps (361 beams, 0.5 degrees) in which
every second line keeps only its even beams: 180 beams 1 degree apart from -90 degrees,
the CARMEN layout of a 180-beam FLASER line (tests/data/README.md says how it was cut).
"""

from __future__ import annotations

import gzip
import math
from pathlib import Path

import numpy as np
import pytest

from core.config import EngineConfig
from core.evaluation.replay import replay
from core.tours.io import TourReader
from core.tours.log_readers import convert_log
from core.tours.summary import summarize_tour

SUBSCANS = Path(__file__).resolve().parents[2] / "data" / "csail_subscans.clf.gz"


@pytest.fixture(scope="module")
def tour(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("subscans") / "csail_subscans.jsonl.gz"
    convert_log(SUBSCANS, path)
    return path


def _scans(path: Path) -> tuple:
    with TourReader(path) as reader:
        return reader.header, [m for m in reader if m.type == "scan"]


def test_every_second_scan_carries_its_own_180_beam_geometry(tour: Path) -> None:
    header, scans = _scans(tour)
    assert header.laser.beam_count == 361
    assert header.laser.angle_increment == pytest.approx(math.radians(0.5))
    own = [scan for scan in scans if scan.laser is not None]
    assert len(scans) == 160 and len(own) == 80
    assert all(scan.laser is None for scan in scans[0::2])
    for scan in scans[1::2]:
        laser = scan.geometry(header.laser)
        assert (laser.beam_count, len(scan.ranges)) == (180, 180)
        assert laser.angle_min == pytest.approx(-math.pi / 2)
        assert laser.angle_increment == pytest.approx(math.radians(1.0))
        assert (laser.range_max, laser.mount) == (header.laser.range_max, header.laser.mount)


def test_sub_scan_beams_point_where_the_full_sweep_beams_do(tour: Path) -> None:
    header, scans = _scans(tour)
    full = header.laser.beam_angles_rad()
    sub = scans[1].geometry(header.laser).beam_angles_rad()
    assert sub == pytest.approx(full[0:360:2], abs=1e-12)
    # Consecutive sweeps 0.2 s apart see nearly the same ranges on the shared beams.
    a = np.array([np.nan if r is None else r for r in scans[0].ranges])[0:360:2]
    b = np.array([np.nan if r is None else r for r in scans[1].ranges])
    both = ~np.isnan(a) & ~np.isnan(b)
    assert both.sum() > 100
    assert np.median(np.abs(a[both] - b[both])) < 0.05


def test_no_return_readings_are_null_in_both_layouts(tour: Path) -> None:
    _, scans = _scans(tour)
    raw = gzip.decompress(SUBSCANS.read_bytes()).decode().split()
    assert sum(scan.ranges.count(None) for scan in scans) == raw.count("81.91")
    assert all(r is None or r < 80.0 for scan in scans for r in scan.ranges)


def test_tour_info_counts_scans_with_their_own_geometry(tour: Path) -> None:
    summary = summarize_tour(tour)
    assert (summary.own_geometry_scans, summary.own_geometries) == (80, 1)
    assert summary.counts["scan"] == 160
    assert summary.distance_m == pytest.approx(13.2, abs=0.1)


def test_replay_maps_the_mixed_layout_log_into_nodes(tour: Path) -> None:
    _, scans = _scans(tour)
    odom_at = {scan.t: (scan.odom.x, scan.odom.y) for scan in scans}
    top = replay(tour, EngineConfig(particles=2, seed=0)).snapshot.top
    assert len(top.nodes) >= 5  # 13.2 m of travel at 2 m node spacing
    mapped = np.linalg.norm(np.diff(top.poses()[:, :2], axis=0), axis=1)
    odometry = np.array([odom_at[node.t] for node in top.nodes])
    travelled = np.linalg.norm(np.diff(odometry, axis=0), axis=1)
    # 13 m of CSAIL corridor: scan matching corrects odometry by decimetres, not metres.
    assert np.abs(mapped - travelled).max() < 0.5
    assert mapped.sum() == pytest.approx(travelled.sum(), rel=0.1)
