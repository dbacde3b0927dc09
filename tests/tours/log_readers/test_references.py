"""Reference trajectories from corrected logs, tied to raw scans by their ranges (real
excerpts of Intel and MIT CSAIL, tests/data/README.md)."""

from pathlib import Path

import numpy as np
import pytest

from core.tours.io import TourReader
from core.tours.log_readers import convert_log, open_log
from core.tours.log_readers.references import (
    RANGE_TOLERANCE_M,
    associate,
    raw_scans,
    read_corrected,
    reference_poses,
)

DATA = Path(__file__).resolve().parents[2] / "data"
INTEL_RAW, INTEL_CORRECTED = DATA / "intel_head260.clf.gz", DATA / "intel_corrected_head.log.gz"
CSAIL_RAW, CSAIL_CORRECTED = DATA / "csail_head120.clf.gz", DATA / "csail_corrected_head.log.gz"
INTEL_SCANS = [169, 178, 187, 196, 205, 215, 224, 233, 242, 251]
CSAIL_SCANS = [61, 64, 67, 70, 76, 83, 90, 97, 104, 111]


def _corrected_times(path: Path) -> list[float]:
    """A log's logger timestamps (last token of its FLASER lines), in file order."""
    from core.tours.log_readers.source_files import open_text

    with open_text(path) as lines:
        return [float(line.split()[-1]) for line in lines if line.startswith("FLASER")]


@pytest.mark.parametrize(
    ("raw", "corrected", "expected"),
    [(INTEL_RAW, INTEL_CORRECTED, INTEL_SCANS), (CSAIL_RAW, CSAIL_CORRECTED, CSAIL_SCANS)],
)
def test_every_corrected_scan_matches_its_raw_scan_exactly(raw, corrected, expected) -> None:
    match = reference_poses(open_log(raw), corrected)
    assert (match.matched, match.unmatched, match.max_residual_m) == (10, 0, 0.0)
    assert sorted(match.poses) == expected
    poses = read_corrected(corrected)
    assert [match.poses[k] for k in expected] == [scan.pose for scan in poses]


@pytest.mark.parametrize(
    ("raw", "corrected"), [(INTEL_RAW, INTEL_CORRECTED), (CSAIL_RAW, CSAIL_CORRECTED)]
)
def test_the_match_is_unambiguous(raw, corrected) -> None:
    """The next-best raw scan differs by decimetres: a neighbour is never mistaken."""
    reader = open_log(raw)
    _, ranges = raw_scans(reader)
    limit = reader.laser.range_max
    for scan in read_corrected(corrected):
        comparable = np.where(np.isnan(ranges), -1.0, ranges)
        theirs = np.where(scan.ranges_m >= limit, -1.0, scan.ranges_m)
        residuals = np.sort(np.abs(comparable - theirs).max(axis=1))
        assert residuals[0] == 0.0 and residuals[1] > 0.1


def test_intel_times_agree_with_the_association() -> None:
    """Independent of the ranges: Intel's corrected timestamps (printed as %g, 6 digits)
    equal the matched raw scans' logger timestamps within that precision (the raw lines'
    own timestamps: a scan held in file order has a tour time of its own)."""
    logger_t = _corrected_times(INTEL_RAW)  # the same last token, of the raw FLASER lines
    times = _corrected_times(INTEL_CORRECTED)
    assert max(abs(logger_t[k] - t) for k, t in zip(INTEL_SCANS, times)) < 5e-3


def test_the_corrected_odometry_fields_are_not_raw_odometry() -> None:
    """Why the association uses ranges: the corrected log's odom fields repeat its pose,
    which is in another frame than the raw odometry (CSAIL's differ by 576 m)."""
    match = reference_poses(open_log(CSAIL_RAW), CSAIL_CORRECTED)
    odom = {
        record.scan_index: record.message.odom
        for record in open_log(CSAIL_RAW).records()
        if record.scan_index in CSAIL_SCANS
    }
    assert all(abs(odom[k].x - match.poses[k].x) > 500 for k in CSAIL_SCANS)


def test_a_missing_raw_scan_leaves_one_corrected_scan_unmatched() -> None:
    reader = open_log(INTEL_RAW)
    _, ranges = raw_scans(reader)
    corrected = read_corrected(INTEL_CORRECTED)
    without = np.delete(ranges, INTEL_SCANS[3], axis=0)
    matches, worst = associate(without, corrected, reader.laser.range_max)
    assert sorted(matches) == [0, 1, 2, 4, 5, 6, 7, 8, 9] and worst <= RANGE_TOLERANCE_M
    assert matches[4] == INTEL_SCANS[4] - 1  # rows after the deleted one shift by one


def test_conversion_writes_a_true_pose_at_each_matched_scan(tmp_path) -> None:
    out = tmp_path / "intel.jsonl"
    report = convert_log(INTEL_RAW, out, reference=INTEL_CORRECTED, decimate=2)
    assert (report.true_poses, report.references_unmatched) == (10, 0)
    with TourReader(out) as reader:
        messages = list(reader)
        header = reader.header
    assert header.provenance.source_files == ["intel_head260.clf.gz", "intel_corrected_head.log.gz"]
    assert "10 of 10 corrected scans matched" in header.provenance.notes
    poses = [m for m in messages if m.type == "true_pose"]
    times = [m.t for m in messages]
    assert times == sorted(times)
    scan_t = {m.t for m in messages if m.type == "scan"}
    # scans 169, 187, ... are odd and dropped by decimate=2; their true poses stay
    kept = [k for k in INTEL_SCANS if k % 2 == 0]
    assert sum(pose.t in scan_t for pose in poses) == len(kept) == 4
    corrected = read_corrected(INTEL_CORRECTED)
    assert [(p.x, p.y, p.theta) for p in poses] == [
        (c.pose.x, c.pose.y, c.pose.theta) for c in corrected
    ]
