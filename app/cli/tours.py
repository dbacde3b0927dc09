"""Tour files: inspect, convert real logs, regenerate the sample tours, the schemas."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from app.cli.recordings import add_recording_arguments

if TYPE_CHECKING:
    from core.tours.revisits import Revisit
    from core.tours.summary import TourSummary

SCHEMA_PATH = Path("docs") / "tour_format.schema.json"
PROTOCOL_SCHEMA_PATH = Path("docs") / "protocol.schema.json"
_PLURAL = {
    "odometry": "odometry",
    "scan": "scans",
    "utterance": "utterances",
    "true_pose": "true_poses",
    "true_relation": "true_relations",
}


def format_summary(summary: TourSummary) -> str:
    """What ``tour info`` prints: one fact a line (``scans: 7374``)."""
    from core.tours.format import MESSAGE_TYPES

    header = summary.header
    laser = header.laser
    lines = [
        f"tour: {header.name}",
        f"file: {summary.path} ({summary.file_bytes / 1e6:.2f} MB)",
        f"description: {header.description}" if header.description else None,
        f"source: {header.provenance.source}; license: {header.license}",
        f"duration: {summary.duration_s:.1f} s ({summary.duration_s / 60:.1f} min)",
        f"distance travelled: {summary.distance_m:.1f} m (odometry)",
        f"true distance: {summary.true_distance_m:.1f} m" if summary.counts["true_pose"] else None,
        f"laser: {laser.beam_count} beams from {math.degrees(laser.angle_min):.1f} deg, "
        f"{math.degrees(laser.angle_increment):.3f} deg apart, range_max {laser.range_max:g} m",
        f"scans with their own geometry: {summary.own_geometry_scans} "
        f"({summary.own_geometries} layouts)"
        if summary.own_geometry_scans
        else None,
        f"node spacing: {header.node_spacing_m:g} m" if header.node_spacing_m else None,
    ]
    lines += [f"{_PLURAL[name]}: {summary.counts[name]}" for name in MESSAGE_TYPES]
    if summary.anticipatory_utterances:
        lines.append(f"anticipatory utterances: {summary.anticipatory_utterances}")
    parts = summary.ground_truth_parts()
    lines.append(f"ground truth: {'yes (' + ', '.join(parts) + ')' if parts else 'no'}")
    return "\n".join(line for line in lines if line is not None)


def format_revisits(revisits: list[Revisit]) -> str:
    """What ``tour drift`` prints: a table, one revisit a line."""
    if not revisits:
        return "no revisits: the true path never returns to an earlier place"
    lines = [
        "earlier scan  later scan  t_later[s]  travelled[m]  dead-reckoning error "
        "between visits [m, deg]  absolute error [m]"
    ]
    for r in revisits:
        lines.append(
            f"{r.earlier_scan:12d} {r.later_scan:11d} {r.later_t:11.1f} "
            f"{r.travelled_m:13.1f}  {r.relative_error_m:10.2f} m "
            f"{r.relative_error_deg:8.1f} deg {r.absolute_error_m:22.2f}"
        )
    return "\n".join(lines)


def _tour_info(args: argparse.Namespace) -> int:
    from core.tours.samples import DEFAULT_TOUR, resolve_tour
    from core.tours.summary import summarize_tour

    summary = summarize_tour(resolve_tour(args.tour or DEFAULT_TOUR))
    print(format_summary(summary))
    return 0


def _tour_drift(args: argparse.Namespace) -> int:
    from core.tours.revisits import find_revisits, read_trajectory
    from core.tours.samples import resolve_tour

    trajectory = read_trajectory(resolve_tour(args.tour))
    revisits = find_revisits(
        trajectory, radius_m=args.radius, min_separation_m=args.separation, every_m=args.every
    )
    print(format_revisits(revisits))
    return 0


def _tour_list(args: argparse.Namespace) -> int:
    from core.tours.samples import list_sample_tours, recipe_paths, sample_tours_dir

    made = set(list_sample_tours())
    print(f"sample tours in {sample_tours_dir()}:")
    for name in sorted(set(recipe_paths()) | made):
        print(f"  {name}{'' if name in made else '  (not generated: run make-tours)'}")
    return 0


def _convert(args: argparse.Namespace) -> int:
    from app.cli.recordings import convert_mcap, reader_options
    from core.tours.log_readers import convert_log

    if (exported := convert_mcap(args)) is not None:
        return exported
    report = convert_log(
        args.input,
        args.output,
        relations=args.relations,
        reference=args.reference,
        decimate=args.decimate,
        name=args.name,
        **reader_options(args),
    )
    print(f"wrote {args.output}")
    for name, value in dataclasses.asdict(report).items():
        if name not in ("source", "output"):
            print(f"{name.replace('_', ' ')}: {value}")
    return 0


def _tour_probe(args: argparse.Namespace) -> int:
    from app.cli.recordings import format_probe
    from core.tours.log_readers.ros_topics import probe

    print(format_probe(probe(args.recording)))
    return 0


def _make_tours(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from core.tours.samples import make_tour, recipe_paths, update_catalog

    names = args.names or list(recipe_paths())
    for name in tqdm(names, desc="make-tours", unit="tour", disable=not sys.stderr.isatty()):
        made = make_tour(name, Path(args.out) if args.out else None)
        print(f"{made.name}: {made.path} ({made.path.stat().st_size / 1e6:.2f} MB) {made.details}")
    if not args.out:
        print(f"updated the catalog in {update_catalog()}")
    return 0


def _schema(args: argparse.Namespace) -> int:
    if args.protocol:
        return _protocol_schema(args.out or str(PROTOCOL_SCHEMA_PATH))
    from core.tours.format import tour_json_schema

    out = args.out or str(SCHEMA_PATH)
    text = json.dumps(tour_json_schema(), indent=2, sort_keys=True) + "\n"
    if out == "-":
        sys.stdout.write(text)
    else:
        Path(out).write_text(text, encoding="utf-8")
        print(f"wrote {out}")
    return 0


def _protocol_schema(out: str) -> int:
    from app.session.protocol import protocol_json_schema, write_schema

    if out == "-":
        # the layout write_schema gives the file
        sys.stdout.write(json.dumps(protocol_json_schema(), indent=1) + "\n")
    else:
        print(f"wrote {write_schema(Path(out))}")
    return 0


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Register this group's subcommands."""
    tour = commands.add_parser("tour", help="inspect tour files").add_subparsers(
        dest="tour_command", required=True
    )
    info = tour.add_parser("info", help="summarize a tour file or sample tour")
    info.add_argument("tour", nargs="?", help="path or sample tour name (default: stata_floor1)")
    info.set_defaults(run=_tour_info)
    tour.add_parser("list", help="list the sample tours").set_defaults(run=_tour_list)
    drift = tour.add_parser(
        "drift",
        help="dead-reckoning error where the true path revisits a place (tours with ground truth)",
    )
    drift.add_argument("tour", help="path or sample tour name")
    drift.add_argument("--radius", type=float, default=2.0, help="revisit radius, m")
    drift.add_argument(
        "--separation", type=float, default=30.0, help="least travel between the two visits, m"
    )
    drift.add_argument(
        "--every",
        type=float,
        default=25.0,
        help="along a long revisit, report one point every so many metres",
    )
    drift.set_defaults(run=_tour_drift)
    probe = tour.add_parser(
        "probe",
        help="list a ROS 1 bag's, ROS 2 bag's or MCAP file's topics and suggest convert flags",
    )
    probe.add_argument("recording", help=".bag file, ROS 2 bag folder, or .mcap file")
    probe.set_defaults(run=_tour_probe)

    convert = commands.add_parser(
        "convert",
        help="convert a real log (CARMEN .clf/.log, MRPT .rawlog, ROS 1 .bag, ROS 2 bag, MCAP) "
        "to the tour format, or a tour to MCAP (OUT.mcap) and back",
    )
    convert.add_argument("input", help="log, recording, tour file or sample tour name")
    convert.add_argument(
        "output", help="tour file to write (.jsonl or .jsonl.gz), or .mcap to export a tour"
    )
    convert.add_argument(
        "--relations",
        help="Freiburg .relations file (default: next to the log with the same stem, if present)",
    )
    convert.add_argument(
        "--reference",
        help="a corrected CARMEN log of the same run: its poses become true_pose messages",
    )
    convert.add_argument("--decimate", type=int, default=1, help="keep every k-th scan")
    convert.add_argument("--name", help="tour name (default: the log's stem)")
    convert.add_argument(
        "--skip-malformed",
        action="store_true",
        help="count malformed log lines instead of stopping at the first",
    )
    add_recording_arguments(convert)
    convert.set_defaults(run=_convert)

    make = commands.add_parser("make-tours", help="regenerate sample tours from recipes")
    make.add_argument("names", nargs="*", help="tours to make (default: all)")
    make.add_argument("--out", help="output folder (default: the sample tours folder)")
    make.set_defaults(run=_make_tours)

    schema = commands.add_parser(
        "schema", help="write the tour format's (or the websocket protocol's) JSON Schema"
    )
    schema.add_argument(
        "--protocol", action="store_true", help="the websocket protocol's schema instead"
    )
    schema.add_argument(
        "--out",
        help=f"file, or - for stdout (default: {SCHEMA_PATH}; with --protocol, "
        f"{PROTOCOL_SCHEMA_PATH})",
    )
    schema.set_defaults(run=_schema)
