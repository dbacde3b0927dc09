"""CARMEN text logs (``.clf``, ``.log``; plain or gzip) read as tour records.

Read:
* ``FLASER n r_1..r_n x y theta odom_x odom_y odom_theta ipc_t host logger_t`` -> a scan
  whose ``odom`` is the odom_* fields. No angles are written: by CARMEN convention the beams
  cover 180 degrees right to left from -90 degrees; the spacing is pi/(n-1) for odd n (181,
  361: both ends included, 0.5 degrees for 361) and pi/n for even n (1 degree for 180).
* ``ROBOTLASER1`` -> a scan with its explicit start angle, resolution and max range; its
  robot pose fields are the scan's odom, and its laser pose relative to its robot pose is
  the mount (T_base_laser), line by line.
* ``ODOM x y theta tv rv accel ipc_t host logger_t`` -> odometry (tv, rv, accel dropped).
* ``PARAM name value ...`` -> provenance notes; ``robot_frontlaser_offset`` (forward, m),
  ``robot_frontlaser_side_offset`` (left, m) and ``robot_frontlaser_angular_offset`` (rad,
  counter-clockwise) are the FLASER mount, as CARMEN's simulator places its laser;
  ``robot_front_laser_max`` the range limit.
Skipped on purpose, counted by type in ``stats.skipped``: ``#`` comments, ``NEFF``, ``SYNC``,
``TRUEPOS``, ``RLASER`` (a rear laser: a tour has one laser), laser lines of the other kind
than the log's first laser line, and any other message type (``RAWLASER*``, ``NMEA-GGA``...).

Geometry: the header's laser is the first laser line's. Every later line has its own (its
beam count, and for ROBOTLASER1 its angles, max range and mount); a scan whose geometry
differs from the header's by more than ``GEOMETRY_TOLERANCE`` carries it as ``laser``
(counted in ``stats.own_geometry_scans``). The tolerance is ten times the 6-decimal print
resolution of CARMEN logs, so print rounding of a recomputed mount is not a new geometry.

Time is the logger timestamp (last token) when the scans' logger times pass
``check_scan_times`` (they advance on most steps and most arrive within the reorder
window); records then pass through a ``ReorderBuffer`` (default window 2.0 s) so they come
out in time order, and one later than the window is clamped to the last released time
(``stats.clamped``). Laser lines keep their file order among themselves: a laser line whose
time steps back behind the one before it is held just after it (``stats.held_scans``), so
only the other messages are sorted around the scans. One laser writes its scans in the order
it takes them; it is their timestamps that jitter (intel.clf: 631 steps back, by up to 0.9 s,
in the middle of turns whose headings in file order advance monotonically). Sorted by those
times, a scan taken 16 degrees of turn earlier would reach the front end after later ones
(and the sorted order zigzags: 150 m more odometry travel, 6,000 degrees more turn).
Otherwise, or when ``nominal_rate_hz`` is given, time is synthesized from file order:
laser line k, and the lines between laser lines k-1 and k, at k / rate
(``stats.synthesized_times``), with ``DEFAULT_RATE_HZ`` unless told.

A range that is not finite, below ``range_min`` (0) or >= ``range_max`` is written as null
(no return). ``range_max`` is, first, the ``range_max_m`` option; else ROBOTLASER1's own max
range; else the ``robot_front_laser_max`` PARAM; else 80 m for FLASER (CARMEN writes
81.83 / 81.91 for "no return").

A malformed line (wrong token count, a non-number) raises TourFormatError naming file and
line; with ``skip_malformed=True`` it is counted in ``stats.malformed`` instead.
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
from core.tours.log_readers.records import LogRecord, ReadStats, no_returns_as_null
from core.tours.log_readers.reorder_buffer import (
    DEFAULT_WINDOW_S,
    ScanClock,
    check_scan_times,
    ordered_records,
    synthesized_time,
)
from core.tours.log_readers.source_files import open_text

RANGE_MAX_PARAMS = ("robot_front_laser_max", "laser_front_laser_max_range")
MOUNT_PARAMS = (
    "robot_frontlaser_offset",
    "robot_frontlaser_side_offset",
    "robot_frontlaser_angular_offset",
)
GEOMETRY_TOLERANCE = 1e-5
# Radish's raw logs scan at about 5 Hz (intel.clf: 13,631 FLASER in 2,691 s; mit-csail.clf:
# 1,988 in 424 s): the rate of a SICK LMS on a 38.4 kbaud serial line.
DEFAULT_RATE_HZ = 5.0


class CarmenLog:
    """A CARMEN log: ``laser``, ``params`` and the time rule at once (one pass over the file),
    time-ordered ``records()`` on demand.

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
        nominal_rate_hz: float | None = None,
    ) -> None:
        if nominal_rate_hz is not None and nominal_rate_hz <= 0.0:
            raise ValueError("nominal_rate_hz must be > 0")
        self.path = Path(path)
        self.range_max_m = range_max_m
        self.reorder_window_s = reorder_window_s
        self.skip_malformed = skip_malformed
        self.params: dict[str, str] = {}
        self.stats = ReadStats()
        self._scan_clock = ScanClock()
        first, logger_times = self._survey()
        self.laser_kind = first.kind
        self.laser = self._geometry(first)
        self.time_check = check_scan_times(logger_times, reorder_window_s)
        self.rate_hz = nominal_rate_hz or (None if self.time_check.usable else DEFAULT_RATE_HZ)

    @property
    def notes(self) -> str:
        """The PARAM lines before the first laser line, as ``name=value`` pairs, and the time
        rule when the log's own times were not kept."""
        pairs = "; ".join(f"{name}={value}" for name, value in self.params.items())
        params = f"CARMEN PARAM: {pairs}" if pairs else "no CARMEN PARAM lines"
        return params if self.rate_hz is None else f"{params}; time: {self._time_source()}"

    def _time_source(self) -> str:
        verdict = f"logger timestamps: {self.time_check.reason}"
        if self.rate_hz is None:
            return f"{verdict}, kept (reordered within {self.reorder_window_s:g} s)"
        return f"synthesized from file order at {self.rate_hz:g} scans/s ({verdict})"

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

    def _survey(self) -> tuple[LaserLine, list[float]]:
        """The first laser line (PARAMs before it into ``params``) and the logger times of
        every laser line of its kind, in file order (unparsable ones left out)."""
        first: LaserLine | None = None
        times: list[float] = []
        for line_number, tokens in self._lines():
            kind = tokens[0]
            if first is None and kind == "PARAM" and len(tokens) >= 3:
                self.params[tokens[1]] = tokens[2]
            elif first is None and kind in LASER_PARSERS:
                try:
                    first = LASER_PARSERS[kind](tokens)
                    times.append(first.logger_t)
                except MalformedLine as error:
                    self._fail(line_number, str(error))
            elif first is not None and kind == first.kind:
                try:
                    times.append(number(tokens[-1], "logger timestamp"))
                except MalformedLine:
                    continue  # reported by records()
        if first is None:
            raise TourFormatError(
                self.path, None, "no FLASER or ROBOTLASER1 line, so the laser geometry is unknown"
            )
        return first, times

    def _param(self, names: tuple[str, ...], default: float) -> float:
        for name in names:
            if name in self.params:
                try:
                    return number(self.params[name], f"PARAM {name}")
                except MalformedLine as error:
                    raise TourFormatError(self.path, None, str(error)) from None
        return default

    def _geometry(self, line: LaserLine) -> LaserGeometry:
        """One line's geometry: its beam layout, mount and range limit (PARAMs else)."""
        n = len(line.ranges_m)
        mount = line.mount or Pose2(
            x=self._param(MOUNT_PARAMS[:1], 0.0),
            y=self._param(MOUNT_PARAMS[1:2], 0.0),
            theta=self._param(MOUNT_PARAMS[2:], 0.0),
        )
        limit = (
            self.range_max_m
            or line.range_max_m
            or self._param(RANGE_MAX_PARAMS, FLASER_RANGE_MAX_M)
        )
        return LaserGeometry(
            mount=mount,
            angle_min=line.angle_min,
            angle_increment=line.angle_increment or carmen_beam_increment(n),
            beam_count=n,
            range_max=limit,
        )

    def _scan(self, line: LaserLine, t_s: float) -> ScanMessage:
        geometry = self._geometry(line)
        own = None if geometry.matches(self.laser, GEOMETRY_TOLERANCE) else geometry
        self.stats.own_geometry_scans += own is not None
        ranges = no_returns_as_null(line.ranges_m, geometry, self.stats)
        return ScanMessage(t=t_s, ranges=ranges, odom=line.odom, laser=own)

    def _parse(self, tokens: list[str], scan_index: int) -> LogRecord | None:
        """The record of one line, or None for a line skipped on purpose (counted)."""
        kind = tokens[0]
        synthetic = None if self.rate_hz is None else synthesized_time(scan_index, self.rate_hz)
        if kind == self.laser_kind:
            line = LASER_PARSERS[kind](tokens)
            t_s = self._scan_clock.time(line.logger_t) if synthetic is None else synthetic
            self.stats.held_scans = self._scan_clock.held
            return LogRecord(self._scan(line, t_s), scan_index)
        if kind == "ODOM":
            odometry = parse_odom(tokens)
            if synthetic is not None:
                odometry = odometry.model_copy(update={"t": synthetic})
            return LogRecord(odometry)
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
                self.stats.synthesized_times += self.rate_hz is not None
                yield record.message.t, record

    def records(self) -> Iterator[LogRecord]:
        """Every record in time order (see the module docstring for clamping)."""
        self.stats = ReadStats(time_source=self._time_source())
        self._scan_clock = ScanClock()
        yield from ordered_records(self._unordered(), self.reorder_window_s, self.stats)

    def scan_times(self, wanted: set[float]) -> tuple[dict[float, float], set[float]]:
        """Tour times of the laser lines named by ``wanted`` times, in one pass.

        Returns (ipc timestamp -> tour time, for the wanted ipc timestamps) and the wanted
        times that are themselves logger timestamps of laser lines. Freiburg relations name
        scans by ipc timestamp; this re-expresses them in tour time.
        """
        ipc_to_tour: dict[float, float] = {}
        logger_times: set[float] = set()
        clock = ScanClock()
        scan_index = -1
        for _, tokens in self._lines():
            if tokens[0] != self.laser_kind:
                continue
            scan_index += 1
            try:
                line = LASER_PARSERS[self.laser_kind](tokens)
            except MalformedLine:
                continue  # reported by records(); a relation to it stays unmatched
            tour_t = clock.time(line.logger_t)
            if self.rate_hz is not None:
                tour_t = synthesized_time(scan_index, self.rate_hz)
            if line.ipc_t in wanted:
                ipc_to_tour.setdefault(line.ipc_t, tour_t)
            if line.logger_t in wanted and self.rate_hz is None and tour_t == line.logger_t:
                logger_times.add(line.logger_t)  # a held scan's logger time is not its time
        return ipc_to_tour, logger_times
