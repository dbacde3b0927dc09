"""Converting a real robot log (CARMEN or MRPT) into a tour file, with relations and narration.

``read_log`` opens a log as a header and a message stream; ``convert_log`` writes a tour,
keeping every k-th scan, merging Freiburg relations at ``t = max(t1, t2)``, a corrected
log's poses as ``true_pose`` messages at the scans they match (``references``), and a
narration whose entries name scans by their index in the original log (before decimation),
each said at that scan's time (even when decimation drops the scan itself).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from core.errors import ConfigError, TourFormatError
from core.tours.format import Provenance, TourHeader, TrueRelationMessage, UtteranceMessage
from core.tours.io import TourWriter
from core.tours.log_readers.carmen import CarmenLog
from core.tours.log_readers.mrpt_rawlog import MrptRawlog
from core.tours.log_readers.records import LogRecord, LogSource, MessageStream, ReadStats
from core.tours.log_readers.references import ReferenceMatch, reference_poses, with_true_poses
from core.tours.log_readers.relations import (
    merge_relations,
    read_relations,
    relation_times,
    to_tour_time,
)
from core.tours.log_readers.ros_log import RosLog
from core.tours.log_readers.ros_recordings import SUFFIXES as ROS_SUFFIXES
from core.tours.log_readers.ros_recordings import is_ros2_bag_folder
from core.tours.log_readers.source_files import log_stem, log_suffix
from core.tours.recipes import ConvertedRecipe, NarrationEntry, NarrationSpec, load_spec

GENERATOR = "semantic-maps core.tours.log_readers (tour format v1)"
RADISH_LICENSE = "CC-BY-3.0"
RADISH_ATTRIBUTION = (
    "Radish: The Robotics Data Set Repository (Howard & Roy) and the "
    "Freiburg slamevaluation data sets, via MOLAorg/mola_test_datasets"
)
READERS = {".clf": CarmenLog, ".log": CarmenLog, ".rawlog": MrptRawlog}
READERS |= dict.fromkeys(ROS_SUFFIXES, RosLog)


@dataclass(frozen=True)
class ConversionReport:
    """What one conversion read and wrote (counts of messages written, per type)."""

    source: str
    output: str
    scans_in_log: int
    scans: int
    odometry: int
    utterances: int
    true_relations: int
    true_poses: int
    references_unmatched: int
    reference_residual_m: float
    relations_matched: int
    relations_unmatched: int
    narration_unplaced: int
    clamped: int
    max_clamp_s: float
    held_scans: int
    malformed_skipped: int
    skipped_lines: tuple[tuple[str, int], ...]

    def summary(self) -> str:
        """One line for a CLI or a log."""
        skipped = ", ".join(f"{kind} {count}" for kind, count in self.skipped_lines) or "none"
        return (
            f"{self.source} -> {self.output}: {self.scans} of {self.scans_in_log} scans, "
            f"{self.odometry} odometry, {self.utterances} utterances, {self.true_relations} "
            f"relations ({self.relations_unmatched} unmatched), {self.true_poses} true poses "
            f"({self.references_unmatched} unmatched), {self.clamped} clamped, "
            f"{self.held_scans} scans held in file order, "
            f"{self.malformed_skipped} malformed skipped; skipped lines: {skipped}"
        )


def open_log(path: str | Path, **reader_options: Any) -> LogSource:
    """The reader for a log, chosen by suffix (``.clf``/``.log``/``.rawlog``, maybe ``.gz``;
    ``.bag``, ``.db3``, ``.mcap``), or a ROS 2 bag folder."""
    reader = RosLog if is_ros2_bag_folder(Path(path)) else READERS.get(log_suffix(path))
    if reader is None:
        raise TourFormatError(
            path,
            None,
            f"unknown log type {log_suffix(path)!r}; expected one of " + ", ".join(READERS),
        )
    return reader(path, **reader_options)


def _header(
    reader: LogSource,
    path: Path,
    name: str | None,
    description: str,
    license: str,
    attribution: str | None,
    node_spacing_m: float | None,
    reference: tuple[Path, ReferenceMatch] | None = None,
) -> TourHeader:
    notes, files = reader.notes, [path.name]
    if reference is not None:
        files.append(reference[0].name)
        notes += f"; true_pose from {reference[0].name}: {reference[1].summary()}"
    provenance = Provenance(
        source=reader.source,
        source_files=files,
        generator=GENERATOR,
        attribution=attribution,
        notes=notes,
    )
    return TourHeader(
        name=name or log_stem(path),
        description=description,
        laser=reader.laser,
        provenance=provenance,
        license=license,
        node_spacing_m=node_spacing_m,
    )


def read_log(
    path: str | Path,
    *,
    name: str | None = None,
    description: str = "",
    license: str = RADISH_LICENSE,
    attribution: str | None = RADISH_ATTRIBUTION,
    node_spacing_m: float | None = None,
    **reader_options: Any,
) -> tuple[TourHeader, Iterator]:
    """A log as (header, time-ordered message stream); the stream's ``stats`` count it all.

    ``reader_options`` go to the reader: ``range_max_m``, ``reorder_window_s``,
    ``skip_malformed`` (CARMEN), ``nominal_rate_hz`` (MRPT).
    """
    reader = open_log(path, **reader_options)
    header = _header(reader, Path(path), name, description, license, attribution, node_spacing_m)
    return header, MessageStream(reader)


def _relations_path(log_path: Path, relations: str | Path | None, auto: bool) -> Path | None:
    if relations is not None:
        return Path(relations)
    guess = log_path.parent / f"{log_stem(log_path)}.relations"
    return guess if auto and guess.exists() else None


def _relation_messages(
    reader: LogSource, path: Path | None
) -> tuple[list[TrueRelationMessage], int]:
    """(relations in tour time sorted by t, unmatched count)."""
    if path is None:
        return [], 0
    relations = read_relations(path)
    ipc_to_tour, tour_times = reader.scan_times(relation_times(relations))
    return to_tour_time(relations, ipc_to_tour, tour_times)


def _narration_by_scan(narration: NarrationSpec | None) -> dict[int, list[NarrationEntry]]:
    by_scan: dict[int, list[NarrationEntry]] = defaultdict(list)
    for k, entry in enumerate(narration.entries if narration else []):
        if entry.at_scan is None or entry.at_scan < 0:
            raise ConfigError(
                f"narration entry {k} ({entry.text!r}) needs at_scan >= 0 for a converted tour"
            )
        by_scan[entry.at_scan].append(entry)
    return by_scan


def _with_narration(
    records: Iterator[LogRecord], by_scan: dict[int, list[NarrationEntry]], decimate: int
) -> Iterator[LogRecord]:
    """Drop all but every ``decimate``-th scan; say each entry at its scan's time."""
    for record in records:
        index = record.scan_index
        if index is None or index % decimate == 0:
            yield record
        for entry in by_scan.pop(index, []) if index is not None else []:
            yield LogRecord(
                UtteranceMessage(
                    t=record.message.t, text=entry.text, source=entry.source, meaning=entry.meaning
                )
            )


def _report(
    in_path: Path,
    out_path: Path,
    stats: ReadStats,
    written: dict[str, int],
    matched: int,
    unmatched: int,
    unplaced: int,
    reference: ReferenceMatch | None,
) -> ConversionReport:
    return ConversionReport(
        source=str(in_path),
        output=str(out_path),
        scans_in_log=stats.messages["scan"],
        scans=written["scan"],
        odometry=written["odometry"],
        utterances=written["utterance"],
        true_relations=written["true_relation"],
        true_poses=written["true_pose"],
        references_unmatched=reference.unmatched if reference else 0,
        reference_residual_m=reference.max_residual_m if reference else 0.0,
        relations_matched=matched,
        relations_unmatched=unmatched,
        narration_unplaced=unplaced,
        clamped=stats.clamped,
        max_clamp_s=stats.max_clamp_s,
        held_scans=stats.held_scans,
        malformed_skipped=stats.malformed,
        skipped_lines=tuple(sorted(stats.skipped.items())),
    )


def convert_log(
    in_path: str | Path,
    out_path: str | Path,
    *,
    relations: str | Path | None = None,
    auto_relations: bool = True,
    reference: str | Path | None = None,
    decimate: int = 1,
    narration: NarrationSpec | None = None,
    name: str | None = None,
    description: str = "",
    license: str = RADISH_LICENSE,
    attribution: str | None = RADISH_ATTRIBUTION,
    node_spacing_m: float | None = None,
    **reader_options: Any,
) -> ConversionReport:
    """Write the tour of a log to ``out_path`` (gzip if it ends in ``.gz``) and report counts.

    ``relations`` defaults to ``<stem>.relations`` next to the log if it exists (unless
    ``auto_relations=False``). ``reference`` is a corrected log whose poses become
    ``true_pose`` messages at the scans they match (``references``). ``decimate=k`` keeps
    scans 0, k, 2k, ... of the original log (true poses are kept for every scan).
    """
    if decimate < 1:
        raise ValueError("decimate must be >= 1")
    in_path, out_path = Path(in_path), Path(out_path)
    reader = open_log(in_path, **reader_options)
    reference_path = Path(reference) if reference is not None else None
    match = reference_poses(reader, reference_path) if reference_path else None
    pair = (reference_path, match) if reference_path and match else None
    header = _header(reader, in_path, name, description, license, attribution, node_spacing_m, pair)
    relation_messages, unmatched = _relation_messages(
        reader, _relations_path(in_path, relations, auto_relations)
    )
    by_scan = _narration_by_scan(narration)
    written: dict[str, int] = defaultdict(int)
    with TourWriter(out_path, header) as writer:
        merged = merge_relations(reader.records(), relation_messages)
        referenced = with_true_poses(merged, match.poses if match else {})
        for record in _with_narration(referenced, by_scan, decimate):
            writer.write(record.message)
            written[record.message.type] += 1
    unplaced = sum(len(entries) for entries in by_scan.values())
    return _report(
        in_path,
        out_path,
        reader.stats,
        written,
        len(relation_messages),
        unmatched,
        unplaced,
        match,
    )


def convert_recipe(
    recipe: ConvertedRecipe, base_dir: str | Path, out_path: str | Path
) -> ConversionReport:
    """Convert the log a recipe names; its paths are relative to ``base_dir`` (the recipe's
    folder). Relations are only those the recipe names (no auto-detection)."""
    base_dir = Path(base_dir)
    narration = load_spec(base_dir / recipe.narration, NarrationSpec) if recipe.narration else None
    return convert_log(
        base_dir / recipe.log,
        out_path,
        relations=base_dir / recipe.relations if recipe.relations else None,
        auto_relations=False,
        reference=base_dir / recipe.reference if recipe.reference else None,
        decimate=recipe.decimate,
        narration=narration,
        name=recipe.name,
        description=recipe.description,
        license=recipe.license,
        attribution=recipe.attribution,
        node_spacing_m=recipe.node_spacing_m,
        **({"range_max_m": recipe.range_max_m} if recipe.range_max_m else {}),
    )
