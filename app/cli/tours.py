"""Tour files: inspect, convert real logs, regenerate the sample tours, the schema."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

SCHEMA_PATH = Path("docs") / "tour_format.schema.json"


def _tour_info(args: argparse.Namespace) -> int:
    from core.tours.samples import DEFAULT_TOUR, resolve_tour
    from core.tours.summary import format_summary, summarize_tour

    summary = summarize_tour(resolve_tour(args.tour or DEFAULT_TOUR))
    print(format_summary(summary))
    return 0


def _tour_drift(args: argparse.Namespace) -> int:
    from core.tours.revisits import find_revisits, format_revisits, read_trajectory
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
    from core.tours.log_readers import convert_log

    report = convert_log(
        args.input,
        args.output,
        relations=args.relations,
        decimate=args.decimate,
        name=args.name,
        skip_malformed=args.skip_malformed,
    )
    print(f"wrote {args.output}")
    for name, value in dataclasses.asdict(report).items():
        if name not in ("source", "output"):
            print(f"{name.replace('_', ' ')}: {value}")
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
    from core.tours.format import tour_json_schema

    text = json.dumps(tour_json_schema(), indent=2, sort_keys=True) + "\n"
    if args.out == "-":
        sys.stdout.write(text)
    else:
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"wrote {args.out}")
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

    convert = commands.add_parser(
        "convert", help="convert a real log (CARMEN .clf/.log, MRPT .rawlog) to the tour format"
    )
    convert.add_argument("input")
    convert.add_argument("output", help="tour file to write (.jsonl or .jsonl.gz)")
    convert.add_argument(
        "--relations",
        help="Freiburg .relations file (default: next to the log with the same stem, if present)",
    )
    convert.add_argument("--decimate", type=int, default=1, help="keep every k-th scan")
    convert.add_argument("--name", help="tour name (default: the log's stem)")
    convert.add_argument(
        "--skip-malformed",
        action="store_true",
        help="count malformed log lines instead of stopping at the first",
    )
    convert.set_defaults(run=_convert)

    make = commands.add_parser("make-tours", help="regenerate sample tours from recipes")
    make.add_argument("names", nargs="*", help="tours to make (default: all)")
    make.add_argument("--out", help="output folder (default: the sample tours folder)")
    make.set_defaults(run=_make_tours)

    schema = commands.add_parser("schema", help="write the tour format's JSON Schema")
    schema.add_argument("--out", default=str(SCHEMA_PATH), help="file, or - for stdout")
    schema.set_defaults(run=_schema)
