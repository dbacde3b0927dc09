"""Mapping a tour: ``replay``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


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


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Register this group's subcommands."""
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
