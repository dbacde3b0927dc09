"""MRPT ``.rawlog`` files (plain or gzip) of odometry and 2D scans, read as tour records.

A rawlog is a stream of serialized objects: a byte ``0x80 | len(class name)``, the class
name, a version byte, the fields, and an end byte ``0x88`` (little-endian numbers). Two
classes are read, in the versions that Radish logs converted by ``carmen2rawlog`` use:
* ``mrpt::obs::CObservationOdometry`` v2: a nested ``CPose2D`` v1 (x, y, phi doubles), a
  label, a uint64 timestamp (100 ns ticks since 1601), and two zero flags (no encoders, no
  velocities) -> odometry;
* ``mrpt::obs::CObservation2DRangeScan`` v7: aperture, rightToLeft, maxRange, a nested
  ``CPose3D`` v3 sensor pose, N float32 ranges, N validity bytes, stdError, timestamp,
  beamAperture, a label and 9 zero bytes -> a scan whose ``odom`` is the pose of the
  odometry object with the same timestamp (the one just before it, in these files).
The reader is strict: an unknown class or version, a flag that changes the layout, a bad
end byte or a truncated object raises TourFormatError with the object's byte offset.

Beam layout: the stored aperture is not trustworthy (it reads pi/2 for 180-degree Radish
scans), so beams follow the CARMEN convention the logs came from: 180 degrees right to left
from -90 degrees (``carmen_beam_increment``). The header's laser is the first scan's; a scan
whose beam count, maxRange or sensor pose differs carries its own ``laser``. Ranges flagged
invalid, not finite, negative or >= maxRange are null; the others are rounded to the
millimetre (they are float32 in the file).

Time: the timestamps of converted Radish rawlogs are synthetic (only their order holds), so
by default a message's time is its timestamp in seconds *relative to the first object's*;
pass ``nominal_rate_hz`` to give scan k and the odometry before it the time k / rate instead.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from core.errors import TourFormatError
from core.tours.format import LaserGeometry, OdometryMessage, Pose2, ScanMessage
from core.tours.log_readers.binary_cursor import ByteCursor
from core.tours.log_readers.carmen_lines import carmen_beam_increment
from core.tours.log_readers.records import LogRecord, ReadStats, no_returns_as_null, tour_scan_times
from core.tours.log_readers.reorder_buffer import DEFAULT_WINDOW_S, ordered_records
from core.tours.log_readers.source_files import open_binary

ODOMETRY_CLASS = "mrpt::obs::CObservationOdometry"
SCAN_CLASS = "mrpt::obs::CObservation2DRangeScan"
SUPPORTED_VERSIONS = {ODOMETRY_CLASS: 2, SCAN_CLASS: 7}
TICKS_PER_S = 10_000_000
MAX_BEAMS = 100_000


def _odometry(cursor: ByteCursor) -> tuple[Pose2, int]:
    """Fields of a CObservationOdometry v2: (pose, timestamp ticks)."""
    cursor.expect_object("mrpt::poses::CPose2D", 1)
    x, y, phi = cursor.unpack("<3d")
    cursor.expect_end("mrpt::poses::CPose2D")
    cursor.label()
    (ticks,) = cursor.unpack("<Q")
    has_encoders, has_velocities = cursor.unpack("<2B")
    if has_encoders or has_velocities:
        cursor.fail("CObservationOdometry with encoders or velocities is not supported")
    return Pose2(x=x, y=y, theta=phi), ticks


def _sensor_pose(cursor: ByteCursor) -> Pose2:
    """A nested CPose3D v3 (x, y, z, then a row-major 3x3 rotation) as a planar mount."""
    cursor.expect_object("mrpt::poses::CPose3D", 3)
    values = cursor.unpack("<12d")
    cursor.expect_end("mrpt::poses::CPose3D")
    x, y, r00, r10 = values[0], values[1], values[3], values[6]
    return Pose2(x=x + 0.0, y=y + 0.0, theta=math.atan2(r10, r00) + 0.0)  # no -0.0


def _scan_fields(cursor: ByteCursor) -> tuple[np.ndarray, float, Pose2, int]:
    """Fields of a CObservation2DRangeScan v7: (ranges, maxRange, mount, timestamp ticks).

    Ranges are float64 metres, right to left, NaN where the validity flag is 0.
    """
    _aperture, right_to_left, range_max = cursor.unpack("<fBf")
    mount = _sensor_pose(cursor)
    (n,) = cursor.unpack("<I")
    if not 1 < n <= MAX_BEAMS:
        cursor.fail(f"CObservation2DRangeScan: implausible beam count {n}")
    ranges = np.frombuffer(cursor.read(4 * n), dtype="<f4").astype(float)
    valid = np.frombuffer(cursor.read(n), dtype=np.uint8)
    ranges[valid == 0] = np.nan
    _std_error, ticks, _beam_aperture = cursor.unpack("<fQf")
    cursor.label()
    if any(cursor.read(9)):
        cursor.fail("CObservation2DRangeScan: intensity or pitch fields are not supported")
    return (ranges if right_to_left else ranges[::-1]), float(range_max), mount, ticks


def _scan_geometry(beam_count: int, range_max: float, mount: Pose2) -> LaserGeometry:
    """A scan's geometry: CARMEN's 180-degree beam layout, its own range limit and mount."""
    return LaserGeometry(
        mount=mount,
        angle_min=-math.pi / 2,
        beam_count=beam_count,
        angle_increment=carmen_beam_increment(beam_count),
        range_max=range_max,
    )


class MrptRawlog:
    """An MRPT rawlog: ``laser`` at once (from the first scan), ``records()`` on demand."""

    source = "converted from MRPT rawlog"

    def __init__(
        self,
        path: str | Path,
        *,
        nominal_rate_hz: float | None = None,
        reorder_window_s: float = DEFAULT_WINDOW_S,
    ) -> None:
        if nominal_rate_hz is not None and nominal_rate_hz <= 0.0:
            raise ValueError("nominal_rate_hz must be > 0")
        self.path = Path(path)
        self.nominal_rate_hz = nominal_rate_hz
        self.reorder_window_s = reorder_window_s
        self.stats = ReadStats()
        self.laser = self._geometry()

    @property
    def notes(self) -> str:
        timing = (
            f"times synthesized at {self.nominal_rate_hz} Hz per scan"
            if self.nominal_rate_hz
            else "times are the rawlog's (synthetic) timestamps "
            "relative to the first object; only their order is meaningful"
        )
        return f"MRPT rawlog; {timing}; ranges rounded to 1 mm"

    def _objects(self) -> Iterator[tuple[str, tuple]]:
        """(class name, fields) of every object, checking each end byte."""
        with open_binary(self.path) as stream:
            cursor = ByteCursor(stream, self.path)
            while (header := cursor.object_header()) is not None:
                name, version = header
                if SUPPORTED_VERSIONS.get(name) != version:
                    what = "version" if name in SUPPORTED_VERSIONS else "class"
                    cursor.fail(f"unsupported {what}: {name} v{version}", at_object=True)
                fields = _odometry(cursor) if name == ODOMETRY_CLASS else _scan_fields(cursor)
                cursor.expect_end(name)
                yield name, fields

    def _geometry(self) -> LaserGeometry:
        for name, fields in self._objects():
            if name == SCAN_CLASS:
                ranges, range_max, mount, _ = fields
                return _scan_geometry(len(ranges), range_max, mount)
        raise TourFormatError(
            self.path, None, "no CObservation2DRangeScan object, so the laser geometry is unknown"
        )

    def _scan(
        self, t_s: float, fields: tuple[np.ndarray, float, Pose2, int], odom: Pose2 | None
    ) -> ScanMessage:
        ranges, range_max, mount, _ = fields
        geometry = _scan_geometry(len(ranges), range_max, mount)
        own = None if geometry.matches(self.laser) else geometry
        self.stats.own_geometry_scans += own is not None
        values = no_returns_as_null(ranges, geometry, self.stats, decimals=3)
        return ScanMessage(t=t_s, ranges=values, odom=odom, laser=own)

    def _unordered(self) -> Iterator[tuple[float, LogRecord]]:
        first_ticks, scans, odom_pose, odom_ticks = None, 0, None, None
        for name, fields in self._objects():
            ticks = fields[-1]
            first_ticks = ticks if first_ticks is None else first_ticks
            t_s = (
                (ticks - first_ticks) / TICKS_PER_S
                if self.nominal_rate_hz is None
                else scans / self.nominal_rate_hz
            )
            if name == ODOMETRY_CLASS:
                odom_pose, odom_ticks = fields
                yield (
                    t_s,
                    LogRecord(
                        OdometryMessage(t=t_s, x=odom_pose.x, y=odom_pose.y, theta=odom_pose.theta)
                    ),
                )
            else:
                odom = odom_pose if odom_ticks == ticks else None
                yield t_s, LogRecord(self._scan(t_s, fields, odom), scans)
                scans += 1

    def records(self) -> Iterator[LogRecord]:
        """Every record in time order; refills ``stats``."""
        self.stats = ReadStats()
        yield from ordered_records(self._unordered(), self.reorder_window_s, self.stats)

    def scan_times(self, wanted: set[float]) -> tuple[dict[float, float], set[float]]:
        """Like ``CarmenLog.scan_times``; a rawlog has no ipc times, so only tour times match."""
        return tour_scan_times(self.records(), wanted)
