import gzip
import math
from pathlib import Path

import pytest

from core.errors import TourFormatError
from core.tours.format import Pose2
from core.tours.log_readers.mrpt_rawlog import MrptRawlog

KILLIAN = Path(__file__).resolve().parents[2] / "data" / "killian_head.rawlog.gz"
SCAN_NAME = b"mrpt::obs::CObservation2DRangeScan"


def _raw() -> bytes:
    return gzip.decompress(KILLIAN.read_bytes())


def test_killian_excerpt_counts_and_geometry():
    log = MrptRawlog(KILLIAN)
    records = list(log.records())
    scans = [r.message for r in records if r.message.type == "scan"]
    assert len(scans) == 100 == _raw().count(SCAN_NAME)
    assert len(records) - len(scans) == 100
    assert log.laser.beam_count == 180 and log.laser.range_max == 81.0
    assert log.laser.angle_min == pytest.approx(-math.pi / 2)
    assert log.laser.angle_increment == pytest.approx(math.radians(1.0))
    assert (log.laser.mount.x, log.laser.mount.y, log.laser.mount.theta) == (0.0, 0.0, 0.0)
    assert [r.scan_index for r in records if r.scan_index is not None] == list(range(100))


def test_first_pair_values_and_odom_attached():
    records = list(MrptRawlog(KILLIAN).records())
    odometry, scan = records[0].message, records[1].message
    assert (odometry.type, scan.type) == ("odometry", "scan")
    assert (odometry.x, odometry.y, odometry.theta) == pytest.approx((1.96, 37.867, -2.012385))
    assert odometry.t == scan.t == 0.0
    assert scan.ranges[:2] == [1.27, 1.32]
    assert scan.odom == Pose2(x=odometry.x, y=odometry.y, theta=odometry.theta)
    assert all(r.message.odom is not None for r in records if r.message.type == "scan")


def test_times_are_relative_synthetic_stamps_in_order():
    times = [r.message.t for r in MrptRawlog(KILLIAN).records()]
    assert all(a <= b for a, b in zip(times, times[1:]))
    steps = {round(b - a, 4) for a, b in zip(times[::2], times[2::2])}
    assert steps <= {0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5}


def test_nominal_rate_gives_scan_k_time_k_over_rate():
    scans = [
        r.message
        for r in MrptRawlog(KILLIAN, nominal_rate_hz=4.0).records()
        if r.message.type == "scan"
    ]
    assert [s.t for s in scans[:3]] == [0.0, 0.25, 0.5]
    assert scans[-1].t == pytest.approx(99 / 4.0)


def _write(tmp_path, data: bytes) -> Path:
    path = tmp_path / "bad.rawlog"
    path.write_bytes(data)
    return path


def test_bad_end_byte_names_its_byte_offset(tmp_path):
    data = bytearray(_raw())
    end_of_first_object = data.index(SCAN_NAME) - 2  # the 0x88 before the scan's header byte
    assert data[end_of_first_object] == 0x88
    data[end_of_first_object] = 0x00
    with pytest.raises(TourFormatError) as caught:
        list(MrptRawlog(_write(tmp_path, bytes(data))).records())
    assert str(caught.value) == (
        f"{tmp_path / 'bad.rawlog'}: byte offset {end_of_first_object}:"
        " bad end byte 0x00 after mrpt::obs::CObservationOdometry "
        "(expected 0x88)"
    )


def test_unknown_class_names_the_object_offset(tmp_path):
    data = _raw()
    second = data.index(SCAN_NAME) - 1
    name = b"mrpt::obs::CObservationImage"
    bad = data[:second] + bytes([0x80 | len(name)]) + name + b"\x01" + data[second + 40 :]
    with pytest.raises(
        TourFormatError,
        match=rf"byte offset {second}: unsupported class: "
        r"mrpt::obs::CObservationImage v1",
    ):
        list(MrptRawlog(_write(tmp_path, bad)).records())


def test_truncated_file_is_an_error(tmp_path):
    with pytest.raises(TourFormatError, match="truncated"):
        list(MrptRawlog(_write(tmp_path, _raw()[:-10])).records())


def test_killian_scans_share_the_header_geometry_and_have_no_null_returns():
    log = MrptRawlog(KILLIAN)
    scans = [r.message for r in log.records() if r.message.type == "scan"]
    assert all(scan.laser is None for scan in scans) and log.stats.own_geometry_scans == 0
    assert log.stats.null_ranges == {}  # every reading is flagged valid and under 81 m
    assert sum(scan.ranges.count(None) for scan in scans) == 0
