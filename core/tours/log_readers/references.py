"""Reference trajectories from "corrected" CARMEN logs, tied to the raw log's scans.

A Radish corrected log (``intel-corrected.log``, ``csail-corrected.log``) is the output of a
SLAM run over the raw log: a subset of its laser lines, each written again with the
corrected pose. Its timestamps cannot be trusted (CSAIL's were printed as ``%g``, so every
one reads 1.13486e+09), and its FLASER ``odom_*`` fields repeat the corrected pose instead
of the raw odometry (checked on every line of both files), so neither time nor odometry
ties a corrected line to its raw scan. What does is the sweep itself: the ranges of a
corrected line are those of one raw scan, printed with the same centimetre precision.

``associate`` walks the corrected scans in order and takes, for each, the nearest raw scan
(largest absolute range difference over the beams) among the next ``window`` raw scans after
the previous match; it is a match if that difference is within the printing precision.
The reference poses then become ``true_pose`` messages at the matched scans' tour times.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.errors import TourFormatError
from core.tours.format import Pose2, ScanMessage, TruePoseMessage
from core.tours.log_readers.carmen_lines import MalformedLine, parse_flaser, pose_of
from core.tours.log_readers.records import LogRecord, LogSource
from core.tours.log_readers.source_files import open_text

# Both logs print ranges in centimetres: one sweep printed twice differs by at most the
# rounding, half a centimetre; the next scan of a moving robot differs by decimetres.
RANGE_TOLERANCE_M = 0.005
# A SLAM run keeps a scan every few tenths of a metre or radian of motion; 1,000 raw scans
# (200 s at Intel's 5 Hz) is longer than any stop in these logs (longest gap: 69 scans).
WINDOW_SCANS = 1000


@dataclass(frozen=True)
class CorrectedScan:
    """One laser line of a corrected log: its ranges (m) and the corrected robot pose."""

    line_number: int
    ranges_m: np.ndarray
    pose: Pose2


@dataclass(frozen=True)
class ReferenceMatch:
    """Corrected poses by raw scan index, and how well the association went."""

    poses: dict[int, Pose2]
    corrected_scans: int
    max_residual_m: float

    @property
    def matched(self) -> int:
        return len(self.poses)

    @property
    def unmatched(self) -> int:
        return self.corrected_scans - self.matched

    def summary(self) -> str:
        """One line for a report or a tour header."""
        return (
            f"{self.matched} of {self.corrected_scans} corrected scans matched to raw scans "
            f"by their ranges (max residual {self.max_residual_m:.3f} m)"
        )


def read_corrected(path: str | Path) -> list[CorrectedScan]:
    """Every FLASER line of a corrected log, in file order; TourFormatError names a bad line."""
    scans = []
    with open_text(path) as lines:
        for line_number, line in enumerate(lines, start=1):
            tokens = line.split()
            if not tokens or tokens[0] != "FLASER":
                continue
            try:
                laser = parse_flaser(tokens)
                n = len(laser.ranges_m)  # the corrected pose precedes the odometry pose
                pose = pose_of(tokens[n + 2 : n + 5], "FLASER pose")
            except MalformedLine as error:
                raise TourFormatError(path, line_number, str(error)) from None
            scans.append(CorrectedScan(line_number, np.array(laser.ranges_m), pose))
    return scans


def _comparable(ranges_m: np.ndarray, range_max_m: float) -> np.ndarray:
    """Ranges with every no-return (NaN, or at/above the limit) as one sentinel, -1."""
    ranges = np.asarray(ranges_m, dtype=float)
    return np.where(np.isfinite(ranges) & (ranges < range_max_m), ranges, -1.0)


def associate(
    raw_ranges_m: np.ndarray,
    corrected: list[CorrectedScan],
    range_max_m: float,
    window: int = WINDOW_SCANS,
    tolerance_m: float = RANGE_TOLERANCE_M,
) -> tuple[dict[int, int], float]:
    """(corrected index -> raw row, max residual of the matches) for raw ranges (n, beams).

    Raw rows are searched in order, each corrected scan among the ``window`` rows after the
    previous match; an unmatched corrected scan leaves the search where it was.
    """
    raw = _comparable(raw_ranges_m, range_max_m)
    matches: dict[int, int] = {}
    start, worst = 0, 0.0
    for k, scan in enumerate(corrected):
        if len(scan.ranges_m) != raw.shape[1] or start >= len(raw):
            continue
        rows = raw[start : start + window]
        residuals = np.abs(rows - _comparable(scan.ranges_m, range_max_m)).max(axis=1)
        best = int(np.argmin(residuals))
        if residuals[best] <= tolerance_m:
            matches[k] = start + best
            worst = max(worst, float(residuals[best]))
            start += best + 1
    return matches, worst


def raw_scans(reader: LogSource) -> tuple[list[int], np.ndarray]:
    """Scan indices (sorted) and their ranges (n, beams; NaN for no return) of a raw log."""
    by_index: dict[int, np.ndarray] = {}
    for record in reader.records():
        if isinstance(record.message, ScanMessage) and record.scan_index is not None:
            by_index[record.scan_index] = record.message.ranges_m()
    indices = sorted(by_index)
    beams = max((len(by_index[k]) for k in indices), default=0)
    ranges = np.full((len(indices), beams), np.nan)
    for row, k in enumerate(indices):
        ranges[row, : len(by_index[k])] = by_index[k]
    return indices, ranges


def reference_poses(reader: LogSource, corrected_path: str | Path) -> ReferenceMatch:
    """The corrected log's poses keyed by the raw log's scan index."""
    corrected = read_corrected(corrected_path)
    indices, ranges = raw_scans(reader)
    if not len(indices):
        return ReferenceMatch({}, len(corrected), 0.0)
    matches, worst = associate(ranges, corrected, reader.laser.range_max)
    poses = {indices[row]: corrected[k].pose for k, row in matches.items()}
    return ReferenceMatch(poses, len(corrected), worst)


def with_true_poses(records: Iterable[LogRecord], poses: dict[int, Pose2]) -> Iterator[LogRecord]:
    """The records, each referenced scan followed by its ``true_pose`` at the scan's time."""
    for record in records:
        yield record
        pose = poses.get(record.scan_index) if record.scan_index is not None else None
        if pose is not None:
            yield LogRecord(
                TruePoseMessage(t=record.message.t, x=pose.x, y=pose.y, theta=pose.theta)
            )
