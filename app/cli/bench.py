"""The benchmark: ``bench``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _bench(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from app.bench.run import main_bench

    with tqdm(desc="bench", unit="run", disable=not sys.stderr.isatty()) as bar:

        def progress(done: int, total: int) -> None:
            bar.total = total
            bar.update(done - bar.n)

        code, text = main_bench(
            args.quick,
            args.particles,
            args.seeds,
            Path(args.out) if args.out else None,
            Path(args.report) if args.report else None,
            progress=progress,
            ray_address=args.ray,
            scaling=[int(n) for n in args.scaling.split(",") if n] if args.scaling else None,
        )
    print(text)
    return code


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Register this group's subcommands."""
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
    bench.add_argument(
        "--scaling",
        metavar="COUNTS",
        help="particle counts, e.g. 10,30,100: the largest that keeps up with real time",
    )
    bench.add_argument(
        "--ray",
        nargs="?",
        const="local",
        metavar="ADDRESS",
        help="run the jobs on Ray: a local instance without ADDRESS, else that cluster "
        "(e.g. auto, ray://head:10001); needs the 'ray' extra",
    )
    bench.set_defaults(run=_bench)
