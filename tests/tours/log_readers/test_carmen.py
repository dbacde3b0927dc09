import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from core.errors import TourFormatError
from core.tours.log_readers.carmen import CarmenLog
from core.tours.log_readers.carmen_lines import carmen_beam_increment

DATA = Path(__file__).resolve().parents[2] / "data"
ACES, CSAIL, INTEL = DATA / "aces_head.clf", DATA / "csail_head.clf", DATA / "intel_head.clf.gz"
ROBOTLASER1 = DATA / "robotlaser1_constructed.clf"


def _types(log: CarmenLog) -> tuple[list, Counter]:
    records = list(log.records())
    return records, Counter(record.message.type for record in records)


def test_aces_excerpt_counts_geometry_and_first_scan():
    log = CarmenLog(ACES)
    records, counts = _types(log)
    assert counts == {"scan": 173, "odometry": 174}
    assert log.stats.skipped == {"#": 9}
    assert log.laser.beam_count == 180
    assert log.laser.angle_min == pytest.approx(-math.pi / 2)
    assert log.laser.angle_increment == pytest.approx(math.radians(1.0))
    assert log.laser.range_max == 80.0
    assert "robot_frontlaser_offset=0.0" in log.notes
    scan = next(r.message for r in records if r.message.type == "scan")
    assert scan.t == pytest.approx(0.110201)
    assert scan.ranges[:3] == [46.56, 47.31, 12.51]
    assert scan.odom.theta == pytest.approx(-1.570796)
    assert records[-1].message.t == pytest.approx(27.469901)


def test_scan_indices_count_laser_lines_in_file_order():
    indices = [r.scan_index for r in CarmenLog(ACES).records() if r.scan_index is not None]
    assert indices == list(range(173))


def test_intel_excerpt_reordered_into_monotonic_time():
    log = CarmenLog(INTEL)
    records, counts = _types(log)
    times = [record.message.t for record in records]
    assert counts == {"scan": 152, "odometry": 297}
    assert all(a <= b for a, b in zip(times, times[1:]))
    assert log.stats.clamped == 0
    assert sorted(times) == times and len(set(times)) > 400


def test_zero_window_clamps_every_message_behind_the_running_maximum():
    log = CarmenLog(INTEL, reorder_window_s=0.0)
    times = [record.message.t for record in log.records()]
    assert all(a <= b for a, b in zip(times, times[1:]))
    # counted with a script over the excerpt's FLASER/ODOM lines, scans first held in file
    # order (159 while scans, too, were sorted by their times)
    assert log.stats.clamped == 152
    assert log.stats.max_clamp_s == pytest.approx(0.70202, abs=1e-5)


def test_scans_keep_file_order_when_their_times_step_back():
    """9 of the excerpt's 152 FLASER lines step back in time; sorted by those times a scan
    would reach the front end after later ones. Scans keep file order, each held one a
    microsecond after the scan before it, and odometry is sorted around them."""
    log = CarmenLog(INTEL)
    scans = [r for r in log.records() if r.message.type == "scan"]
    assert [r.scan_index for r in scans] == list(range(152))
    assert log.stats.held_scans == 9
    steps = np.diff([r.message.t for r in scans])
    assert np.all(steps > 0) and np.sum(np.isclose(steps, 1e-6, rtol=0, atol=1e-9)) >= 1


def test_intel_no_return_readings_become_null():
    nulls = sum(
        r.message.ranges.count(None) for r in CarmenLog(INTEL).records() if r.message.type == "scan"
    )
    assert nulls == 2153


def test_csail_has_361_half_degree_beams_and_81_91_is_null():
    log = CarmenLog(CSAIL)
    records, counts = _types(log)
    assert counts == {"scan": 22}
    assert log.laser.beam_count == 361
    assert log.laser.angle_increment == pytest.approx(math.radians(0.5))
    assert log.laser.beam_angles_rad()[-1] == pytest.approx(math.pi / 2)
    assert sum(r.message.ranges.count(None) for r in records) == 1653
    assert all(r.message.odom is not None for r in records)


def test_range_max_option_overrides_default():
    log = CarmenLog(ACES, range_max_m=10.0)
    scan = next(r.message for r in log.records() if r.message.type == "scan")
    assert scan.ranges[:3] == [None, None, None] and log.laser.range_max == 10.0


def test_beam_increment_convention():
    assert carmen_beam_increment(180) == pytest.approx(math.radians(1.0))
    assert carmen_beam_increment(181) == pytest.approx(math.radians(1.0))
    assert carmen_beam_increment(361) == pytest.approx(math.radians(0.5))


def test_robotlaser1_geometry_mount_odom_and_skips():
    log = CarmenLog(ROBOTLASER1)
    records, counts = _types(log)
    assert counts == {"scan": 2, "odometry": 1}
    assert log.stats.skipped == {"#": 2, "FLASER": 1}
    laser = log.laser
    assert (laser.beam_count, laser.range_max) == (181, 81.9)
    assert laser.angle_min == pytest.approx(-1.570796)
    assert laser.angle_increment == pytest.approx(0.017453)
    assert (laser.mount.x, laser.mount.y, laser.mount.theta) == pytest.approx(
        (0.22, 0, 0), abs=1e-5
    )
    scans = [r.message for r in records if r.message.type == "scan"]
    assert [s.t for s in scans] == pytest.approx([0.1, 0.3])
    assert scans[1].odom.x == pytest.approx(1.1)
    assert scans[0].ranges.count(None) == 7 and scans[0].ranges[1] == 1.01


def _corrupt(tmp_path, line_number: int, edit) -> str:
    lines = ACES.read_text().splitlines()
    lines[line_number - 1] = edit(lines[line_number - 1])
    path = tmp_path / "bad.clf"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize(
    "line_number, edit, reason",
    [
        (
            15,
            lambda line: line.rsplit(" ", 4)[0] + " " + line.rsplit(" ", 3)[1] + " nohost 0.11",
            "FLASER: 190 tokens, expected 191 for 180 ranges",
        ),
        (
            15,
            lambda line: line.replace(" 12.51 ", " abc ", 1),
            "FLASER range 2: 'abc' is not a number",
        ),
        (16, lambda line: line + " 7", "ODOM: 11 tokens, expected 10"),
    ],
)
def test_malformed_line_names_file_and_line(tmp_path, line_number, edit, reason):
    path = _corrupt(tmp_path, line_number, edit)
    with pytest.raises(TourFormatError) as caught:
        list(CarmenLog(path).records())
    assert str(caught.value) == f"{path}:{line_number}: {reason}"


def test_skip_malformed_counts_instead_of_raising(tmp_path):
    path = _corrupt(tmp_path, 16, lambda line: line + " 7")
    log = CarmenLog(path, skip_malformed=True)
    _, counts = _types(log)
    assert counts == {"scan": 173, "odometry": 173}
    assert log.stats.malformed == 1
    assert log.stats.malformed_reasons == ["line 16: ODOM: 11 tokens, expected 10"]


def test_log_without_laser_lines_is_an_error(tmp_path):
    path = tmp_path / "odom_only.clf"
    path.write_text("ODOM 0 0 0 0 0 0 1.0 nohost 0.5\n")
    with pytest.raises(TourFormatError, match="no FLASER or ROBOTLASER1 line"):
        CarmenLog(path)


CSAIL_CORRECTED = DATA / "csail_corrected_head.log.gz"
INTEL_CORRECTED = DATA / "intel_corrected_head.log.gz"


def _scans(log: CarmenLog) -> list:
    return [r.message for r in log.records() if r.message.type == "scan"]


def test_intel_81_83_readings_are_null_and_counted_by_cause():
    log = CarmenLog(INTEL)
    nulls = sum(scan.ranges.count(None) for scan in _scans(log))
    assert nulls == 2153 == log.stats.null_ranges["at or beyond range_max"]
    assert log.stats.null_ranges == {"at or beyond range_max": 2153}


def test_nan_inf_and_negative_range_tokens_are_null(tmp_path):
    def edit(line: str) -> str:
        tokens = line.split()
        tokens[2:6] = ["nan", "inf", "-0.50", "0.00"]
        return " ".join(tokens)

    log = CarmenLog(_corrupt(tmp_path, 15, edit))
    first = _scans(log)[0]
    assert first.ranges[:4] == [None, None, None, 0.0]
    assert log.stats.null_ranges == {"invalid": 2, "below range_min": 1}


def test_a_scan_of_another_beam_count_carries_its_own_geometry(tmp_path):
    def halve(line: str) -> str:  # keep the even beams of a 180-beam line: 90 beams, 2 deg
        tokens = line.split()
        return " ".join(["FLASER", "90", *tokens[2:182:2], *tokens[182:]])

    log = CarmenLog(_corrupt(tmp_path, 17, halve))  # the second FLASER line
    scans = _scans(log)
    assert (len(scans), log.stats.own_geometry_scans) == (173, 1)
    assert log.laser.beam_count == 180 and scans[0].laser is None
    own = scans[1].laser
    assert (own.beam_count, own.angle_min) == (90, pytest.approx(-math.pi / 2))
    assert own.angle_increment == pytest.approx(math.radians(2.0))
    assert all(scan.laser is None for scan in scans[2:])


def test_frontlaser_params_give_the_mount_forward_left_and_ccw(tmp_path):
    params = [
        "PARAM robot_frontlaser_offset 0.12 nohost 0",
        "PARAM robot_frontlaser_side_offset -0.03 nohost 0",
        "PARAM robot_frontlaser_angular_offset 0.05 nohost 0",
    ]
    path = tmp_path / "mounted.clf"
    aces = [line for line in ACES.read_text().splitlines() if "frontlaser" not in line]
    path.write_text("\n".join(params + aces) + "\n")
    mount = CarmenLog(path).laser.mount
    assert (mount.x, mount.y, mount.theta) == (0.12, -0.03, 0.05)


def test_robotlaser1_mount_is_each_lines_laser_pose_in_its_robot_frame(tmp_path):
    # Robot at (1.1, 2.0) heading 90 deg; the laser 0.30 m ahead, 0.05 m to the right and
    # turned 0.1 rad counter-clockwise, written in the odometry frame as CARMEN does.
    x, y, heading = 1.1 + 0.05, 2.0 + 0.30, 1.570796 + 0.1
    lines = ROBOTLASER1.read_text().splitlines()
    tokens = lines[-1].split()
    tokens[-14:-11] = [f"{x:.6f}", f"{y:.6f}", f"{heading:.6f}"]
    lines[-1] = " ".join(tokens)
    path = tmp_path / "mounts.clf"
    path.write_text("\n".join(lines) + "\n")
    log = CarmenLog(path)
    first, second = _scans(log)
    assert first.laser is None and log.stats.own_geometry_scans == 1
    mount = second.geometry(log.laser).mount
    assert (mount.x, mount.y, mount.theta) == pytest.approx((0.30, -0.05, 0.1), abs=2e-6)


def test_print_rounding_of_a_recomputed_mount_is_not_a_new_geometry(tmp_path):
    lines = ROBOTLASER1.read_text().splitlines()
    lines[-1] = lines[-1].replace(" 1.100000 2.220000 ", " 1.100001 2.219999 ", 1)
    path = tmp_path / "rounded.clf"
    path.write_text("\n".join(lines) + "\n")
    log = CarmenLog(path)
    assert [scan.laser for scan in _scans(log)] == [None, None]


def test_percent_g_timestamps_are_replaced_by_file_order_time():
    log = CarmenLog(CSAIL_CORRECTED)
    records = list(log.records())
    assert not log.time_check.usable
    assert log.time_check.reason == "0 of 9 steps advance, 0 of 10 scans late"
    scan_t = [r.message.t for r in records if r.scan_index is not None]
    assert scan_t == pytest.approx([k / 5.0 for k in range(10)])
    assert log.stats.synthesized_times == len(records) == 131
    assert log.stats.clamped == 0 and "synthesized from file order at 5" in log.notes


def test_corrected_intel_times_are_kept_and_its_zero_stamped_odom_lines_clamped():
    log = CarmenLog(INTEL_CORRECTED)
    records = list(log.records())
    times = [r.message.t for r in records]
    assert log.time_check.usable and log.stats.synthesized_times == 0
    assert all(a <= b for a, b in zip(times, times[1:]))
    assert log.stats.clamped == 9  # the "ODOM ... 0 pippo 0" line after each FLASER but the last
    assert [r.message.t for r in records if r.scan_index is not None][0] == 32.9068


def test_nominal_rate_forces_file_order_time():
    log = CarmenLog(ACES, nominal_rate_hz=10.0)
    scans = [r for r in log.records() if r.scan_index is not None]
    assert [r.message.t for r in scans[:3]] == pytest.approx([0.0, 0.1, 0.2])
    assert scans[-1].message.t == pytest.approx(17.2)


def test_a_one_beam_laser_line_is_malformed(tmp_path):
    path = _corrupt(
        tmp_path,
        15,
        lambda line: " ".join(["FLASER", "1", *line.split()[2:3], *line.split()[182:]]),
    )
    with pytest.raises(TourFormatError, match="FLASER: 1 ranges, a scan needs at least 2"):
        list(CarmenLog(path).records())
