"""Map a tour and draw the top particle, as the paper's Figure 9 does.

    python docs/examples/replay_and_plot.py stata_floor1 --out stata_floor1.png

Runs the particle filter over the whole tour (a sample tour name or a tour file), prints
the paper's metrics when the tour has ground truth, and writes the map: occupancy grid,
nodes coloured by their likeliest label, edges by kind, the true path dashed.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from app.plots import plot_map
from core.config import EngineConfig
from core.evaluation.replay import replay
from core.tours.samples import resolve_tour


def text_of(value: object) -> str:
    """A metric as text: numbers to 3 decimals, nested tables as "key value" lists."""
    if isinstance(value, dict):
        return ", ".join(f"{key} {text_of(inner)}" for key, inner in value.items()) or "none"
    return f"{value:.3f}" if isinstance(value, float) else str(value)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tour", nargs="?", default="stata_floor1")
    parser.add_argument("--particles", type=int, default=5)
    parser.add_argument("--baseline", action="store_true", help="no language-proposed edges")
    parser.add_argument("--out", default="map.png")
    args = parser.parse_args()
    config = EngineConfig(particles=args.particles, seed=0)
    result = replay(resolve_tour(args.tour), config.for_baseline() if args.baseline else config)
    print(f"{len(result.engine.nodes)} nodes")
    for name, value in result.metrics.items():
        print(f"{name}: {text_of(value)}")
    print(f"wrote {plot_map(result, Path(args.out))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
