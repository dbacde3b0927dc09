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
    bench.set_defaults(run=_bench)
