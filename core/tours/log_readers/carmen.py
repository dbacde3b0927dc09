"""CARMEN text logs (``.clf``, ``.log``; plain or gzip) read as tour records.

Read:
* ``FLASER n r_1..r_n x y theta odom_x odom_y odom_theta ipc_t host logger_t`` -> a scan
  whose ``odom`` is the odom_* fields. No angles are written: by CARMEN convention the beams
  cover 180 degrees right to left from -90 degrees; the spacing is pi/(n-1) for odd n (181,
  361: both ends included, 0.5 degrees for 361) and pi/n for even n (1 degree for 180).
* ``ROBOTLASER1`` -> a scan with its explicit start angle, resolution and max range; its
  robot pose fields are the scan's odom, and laser pose minus robot pose gives the mount.
* ``ODOM x y theta tv rv accel ipc_t host logger_t`` -> odometry (tv, rv, accel dropped).
* ``PARAM name value ...`` -> provenance notes; ``robot_frontlaser_offset`` (and its
  ``_side_offset`` / ``_angular_offset``) set the laser mount, ``robot_front_laser_max``
  the range limit.
Skipped on purpose, counted by type in ``stats.skipped``: ``#`` comments, ``NEFF``, ``SYNC``,
``TRUEPOS``, ``RLASER`` (a rear laser: a tour has one laser), laser lines of the other kind
than the log's first laser line, and any other message type (``RAWLASER*``, ``NMEA-GGA``...).

Time is the logger timestamp (last token). Logger timestamps may step backwards (intel.clf);
records pass through a ``ReorderBuffer`` (default window 2.0 s) so they come out in time
order; one later than the window is clamped to the last released time and counted in
``stats.clamped``.

A range >= ``range_max`` is written as null (no return). ``range_max`` is, first, the
``range_max_m`` option; else the ``robot_front_laser_max`` PARAM; else 80 m for FLASER
(CARMEN writes 81.83 / 81.91 for "no return"); ROBOTLASER1 carries its own max range.

A malformed line (wrong token count, a non-number, a beam count unlike the first laser
line's) raises TourFormatError naming file and line; with ``skip_malformed=True`` it is
counted in ``stats.malformed`` instead.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from core.errors import TourFormatError
from core.tours.format import LaserGeometry, Pose2, ScanMessage
from core.tours.log_readers.carmen_lines import (
    FLASER_RANGE_MAX_M,
    LASER_PARSERS,
    LaserLine,
    MalformedLine,
    carmen_beam_increment,
    number,
    parse_odom,
)
from core.tours.log_readers.records import LogRecord, ReadStats
from core.tours.log_readers.reorder_buffer import DEFAULT_WINDOW_S, ordered_records
from core.tours.log_readers.source_files import open_text

RANGE_MAX_PARAMS = ("robot_front_laser_max", "laser_front_laser_max_range")
MOUNT_PARAMS = (
    "robot_frontlaser_offset",
    "robot_frontlaser_side_offset",
    "robot_frontlaser_angular_offset",
)


class CarmenLog:
    """A CARMEN log: ``laser`` and ``params`` at once, time-ordered ``records()`` on demand.

    Each call of ``records()`` reads the file again from the start and refills ``stats``.
    """

    source = "converted from CARMEN log"

    def __init__(
        self,
        path: str | Path,
        *,
        range_max_m: float | None = None,
        reorder_window_s: float = DEFAULT_WINDOW_S,
        skip_malformed: bool = False,
    ) -> None:
        self.path = Path(path)
        self.reorder_window_s = reorder_window_s
        self.skip_malformed = skip_malformed
        self.params: dict[str, str] = {}
        self.stats = ReadStats()
        first = self._first_laser_line()
        self.laser_kind = first.kind
        self.laser = self._geometry(first, range_max_m)

    @property
    def notes(self) -> str:
        """The PARAM lines before the first laser line, as ``name=value`` pairs."""
        pairs = "; ".join(f"{name}={value}" for name, value in self.params.items())
        return f"CARMEN PARAM: {pairs}" if pairs else "no CARMEN PARAM lines"

    def _lines(self) -> Iterator[tuple[int, list[str]]]:
        """(1-based line number, tokens) of every non-blank line."""
        with open_text(self.path) as lines:
            for line_number, line in enumerate(lines, start=1):
                tokens = line.split()
                if tokens:
                    yield line_number, tokens

    def _fail(self, line_number: int, reason: str) -> None:
        if not self.skip_malformed:
            raise TourFormatError(self.path, line_number, reason)
        self.stats.count_malformed(f"line {line_number}: {reason}")

    def _first_laser_line(self) -> LaserLine:
        for line_number, tokens in self._lines():
            kind = tokens[0]
            if kind == "PARAM" and len(tokens) >= 3:
                self.params[tokens[1]] = tokens[2]
            elif kind in LASER_PARSERS:
                try:
                    return LASER_PARSERS[kind](tokens)
                except MalformedLine as error:
                    self._fail(line_number, str(error))
        raise TourFormatError(
            self.path, None, "no FLASER or ROBOTLASER1 line, so the laser geometry is unknown"
        )

    def _param(self, names: tuple[str, ...], default: float) -> float:
        for name in names:
            if name in self.params:
                try:
                    return number(self.params[name], f"PARAM {name}")
                except MalformedLine as error:
                    raise TourFormatError(self.path, None, str(error)) from None
        return default

    def _geometry(self, first: LaserLine, range_max_m: float | None) -> LaserGeometry:
        """Beam layout from the first laser line, mount and range limit from PARAMs."""
        n = len(first.ranges_m)
        mount = first.mount or Pose2(
            x=self._param(MOUNT_PARAMS[:1], 0.0),
            y=self._param(MOUNT_PARAMS[1:2], 0.0),
            theta=self._param(MOUNT_PARAMS[2:], 0.0),
        )
        limit = (
            range_max_m or first.range_max_m or self._param(RANGE_MAX_PARAMS, FLASER_RANGE_MAX_M)
        )
        return LaserGeometry(
            mount=mount,
            angle_min=first.angle_min,
            angle_increment=first.angle_increment or carmen_beam_increment(n),
            beam_count=n,
            range_max=limit,
        )

    def _scan(self, line: LaserLine) -> ScanMessage:
        if len(line.ranges_m) != self.laser.beam_count:
            raise MalformedLine(
                f"{line.kind}: {len(line.ranges_m)} ranges, the first laser "
                f"line had {self.laser.beam_count}"
            )
        limit = self.laser.range_max
        ranges = [None if r >= limit else r for r in line.ranges_m]
        return ScanMessage(t=line.logger_t, ranges=ranges, odom=line.odom)

    def _parse(self, tokens: list[str], scan_index: int) -> LogRecord | None:
        """The record of one line, or None for a line skipped on purpose (counted)."""
        kind = tokens[0]
        if kind == self.laser_kind:
            return LogRecord(self._scan(LASER_PARSERS[kind](tokens)), scan_index)
        if kind == "ODOM":
            return LogRecord(parse_odom(tokens))
        if kind != "PARAM":
            self.stats.skipped["#" if kind.startswith("#") else kind] += 1
        return None

    def _unordered(self) -> Iterator[tuple[float, LogRecord]]:
        scan_index = 0
        for line_number, tokens in self._lines():
            try:
                record = self._parse(tokens, scan_index)
            except MalformedLine as error:
                self._fail(line_number, str(error))
                record = None
            scan_index += tokens[0] == self.laser_kind
            if record is not None:
                yield record.message.t, record

    def records(self) -> Iterator[LogRecord]:
        """Every record in time order (see the module docstring for clamping)."""
        self.stats = ReadStats()
        yield from ordered_records(self._unordered(), self.reorder_window_s, self.stats)

    def scan_times(self, wanted: set[float]) -> tuple[dict[float, float], set[float]]:
        """Tour times of the laser lines named by ``wanted`` times, in one pass.

        Returns (ipc timestamp -> logger timestamp, for the wanted ipc timestamps) and the
        wanted times that are themselves logger timestamps of laser lines. Freiburg
        relations name scans by ipc timestamp; this re-expresses them in tour time.
        """
        ipc_to_logger: dict[float, float] = {}
        logger_times: set[float] = set()
        for _, tokens in self._lines():
            if tokens[0] != self.laser_kind:
                continue
            try:
                line = LASER_PARSERS[self.laser_kind](tokens)
            except MalformedLine:
                continue  # reported by records(); a relation to it stays unmatched
            if line.ipc_t in wanted:
                ipc_to_logger.setdefault(line.ipc_t, line.logger_t)
            if line.logger_t in wanted:
                logger_times.add(line.logger_t)
        return ipc_to_logger, logger_times
