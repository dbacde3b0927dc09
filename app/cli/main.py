"""The ``semantic-maps`` command line.

Every project error becomes one line on stderr and exit status 2; nothing heavy is
imported until a subcommand needs it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from core.errors import SemanticMapsError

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


def _replay(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from core.config import EngineConfig
    from core.evaluation.replay import replay
    from core.tours.samples import resolve_tour

    path = resolve_tour(args.tour)
    config = EngineConfig(particles=args.particles, seed=args.seed)
    config = config.for_baseline() if args.baseline else config
    with tqdm(
        total=100,
        desc=f"replay {args.tour}",
        unit="%",
        bar_format=("{l_bar}{bar}| {n:.0f}% [{elapsed}<{remaining}]"),
    ) as bar:
        result = replay(
            path, config, progress=lambda f: bar.update(100 * f - bar.n), name=args.tour
        )
    print(result.summary())
    if args.out:
        Path(args.out).write_text(json.dumps(result.to_dict(), indent=1) + "\n")
        print(f"wrote {args.out}")
    if args.plot:
        from app.plots import plot_map

        print(f"wrote {plot_map(result, Path(args.plot))}")
    return 0


def _parse(args: argparse.Namespace) -> int:
    from core.language.parser import main_parse

    code, text = main_parse(" ".join(args.text), args.json)
    print(text)
    return code


def _eval_parser(args: argparse.Namespace) -> int:
    from core.language.stata_corpus import main_eval

    code, text = main_eval(Path(args.corpus) if args.corpus else None)
    print(text)
    return code


def _train_grounding(args: argparse.Namespace) -> int:
    from core.language.training.fitting import main_train

    code, text = main_train(Path(args.out), seed=args.seed)
    print(text)
    return code


def _bench(args: argparse.Namespace) -> int:
    from app.bench.run import main_bench

    code, text = main_bench(
        args.quick,
        args.particles,
        args.seeds,
        Path(args.out) if args.out else None,
        Path(args.report) if args.report else None,
    )
    print(text)
    return code


def _serve(args: argparse.Namespace) -> int:
    from app.server.factory import main_serve

    return main_serve(args.tour, args.host, args.port, args.viser_port)


def _stream(args: argparse.Namespace) -> int:
    from app.clients.streamer import main_stream

    code, text = main_stream(args.tour, args.url, args.speed, args.token)
    print(text)
    return code


def _schema(args: argparse.Namespace) -> int:
    from core.tours.format import tour_json_schema

    text = json.dumps(tour_json_schema(), indent=2, sort_keys=True) + "\n"
    if args.out == "-":
        sys.stdout.write(text)
    else:
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"wrote {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="semantic-maps", description=("Learn semantic maps from narrated robot tours.")
    )
    commands = parser.add_subparsers(dest="command", required=True)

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

    run = commands.add_parser("replay", help="map a tour with the particle filter")
    run.add_argument("tour", help="path or sample tour name")
    run.add_argument("--particles", type=int, default=10)
    run.add_argument("--seed", type=int, default=0)
    run.add_argument(
        "--baseline", action="store_true", help="the paper's baseline: no semantic loop closures"
    )
    run.add_argument("--out", help="write the result JSON here")
    run.add_argument("--plot", help="draw the top particle (PNG) here")
    run.set_defaults(run=_replay)

    words = commands.add_parser("parse", help="parse an utterance into spatial description clauses")
    words.add_argument("text", nargs="+", help="the utterance")
    words.add_argument("--json", action="store_true", help="print JSON")
    words.set_defaults(run=_parse)

    evaluate = commands.add_parser(
        "eval-parser",
        help="score the parser on the Stata route-direction corpus (annotated SDC spans)",
    )
    evaluate.add_argument("--corpus", help="corpus folder (default: the shipped copy)")
    evaluate.set_defaults(run=_eval_parser)

    train = commands.add_parser(
        "train-grounding",
        help="generate the grounding corpus, train the G3 model, print held-out accuracy",
    )
    train.add_argument(
        "--out",
        default="core/language/training/grounding_weights.json",
        help="weights file to write",
    )
    train.add_argument("--seed", type=int, default=0)
    train.set_defaults(run=_train_grounding)

    bench = commands.add_parser(
        "bench",
        help="every sample tour, semantic and baseline, over "
        "seeds: the paper's tables, speed, figures",
    )
    bench.add_argument("--quick", action="store_true", help="a reduced set (< 3 minutes)")
    bench.add_argument("--particles", type=int, default=10)
    bench.add_argument("--seeds", type=int, default=3)
    bench.add_argument("--out", default="bench.json", help="JSON results")
    bench.add_argument("--report", help="Markdown report, e.g. docs/BENCHMARKS.md")
    bench.set_defaults(run=_bench)

    serve = commands.add_parser(
        "serve", help="the web application: API, websockets and the viser scene, replaying a tour"
    )
    serve.add_argument("--tour", help="sample tour name or path (default: stata_floor1)")
    serve.add_argument("--host")
    serve.add_argument("--port", type=int)
    serve.add_argument("--viser-port", type=int)
    serve.set_defaults(run=_serve)

    stream = commands.add_parser(
        "stream", help="play a tour file into a live session, as a robot would"
    )
    stream.add_argument("tour", help="path or sample tour name")
    stream.add_argument(
        "--url",
        required=True,
        help="ws://HOST:PORT/ws/sessions/ID/input, "
        "or the server's http:// base URL to create a live session",
    )
    stream.add_argument("--speed", type=float, default=1.0, help="real-time factor")
    stream.add_argument("--token", help="guide token, when the server requires one")
    stream.set_defaults(run=_stream)

    schema = commands.add_parser("schema", help="write the tour format's JSON Schema")
    schema.add_argument("--out", default=str(SCHEMA_PATH), help="file, or - for stdout")
    schema.set_defaults(run=_schema)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    run: Callable[[argparse.Namespace], int] = args.run
    try:
        return run(args)
    except SemanticMapsError as error:
        print(f"semantic-maps: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("semantic-maps: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
