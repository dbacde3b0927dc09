"""Conversion speed of every log format: ``python -m tests.benchmarks.conversion [--runs K]``.

The aces sample tour is written as a ROS 1 bag, a ROS 2 bag (sqlite3 and MCAP storage) and
an MCAP file (CDR) with the real writers (``ros_recording_writer``); each is converted back
with ``convert_log`` K times, beside the CARMEN log the tour came from, in the same run. It
prints messages per second (median and range over the runs) per format.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from core.tours.io import count_messages
from core.tours.log_readers.conversion import convert_log
from core.tours.log_readers.ros_recording_writer import (
    write_ros1_bag,
    write_ros2_bag,
    write_ros_mcap,
)
from core.tours.samples import resolve_tour, sample_tours_dir

WRITERS: dict[str, Callable[[Path, Path], object]] = {
    "ROS 1 bag": lambda tour, out: write_ros1_bag(tour, out),
    "ROS 2 bag, sqlite3": lambda tour, out: write_ros2_bag(tour, out, storage="sqlite3"),
    "ROS 2 bag, MCAP storage": lambda tour, out: write_ros2_bag(tour, out, storage="mcap"),
    "MCAP file (CDR)": lambda tour, out: write_ros_mcap(tour, out),
}
SUFFIXES = {"ROS 1 bag": ".bag", "MCAP file (CDR)": ".mcap"}


def timed(source: Path, folder: Path, runs: int) -> list[float]:
    """Seconds of each of ``runs`` conversions of ``source`` to a tour."""
    seconds = []
    for k in range(runs):
        start = time.perf_counter()
        convert_log(source, folder / f"back{k}.jsonl")
        seconds.append(time.perf_counter() - start)
    return seconds


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    tour = resolve_tour("aces")
    messages = count_messages(tour)
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        sources = {"CARMEN .clf.gz": sample_tours_dir() / "sources" / "aces" / "aces.clf.gz"}
        for name, write in WRITERS.items():
            out = folder / ("recording" + str(len(sources)) + SUFFIXES.get(name, ""))
            write(tour, out)
            sources[name] = out
        print(f"aces: {messages} messages, {args.runs} runs each (msg/s: median, min-max)")
        for name, source in sources.items():
            rates = [messages / s for s in timed(source, folder, args.runs)]
            print(f"{name:26s} {statistics.median(rates):8.0f}  {min(rates):6.0f}-{max(rates):.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
