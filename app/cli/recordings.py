"""The ROS and MCAP side of ``convert`` and ``tour probe``: the topic flags, the reader
options they become, the probe's table, and tours to MCAP and back."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pathlib import Path

    from core.formats.mcap_export import MapLayers
    from core.tours.log_readers.ros_topics import Probe

ROS_FLAGS = ("scan_topic", "odom_topic", "utterance_topic", "truth_topic", "base_frame")
ROS_LICENSE = "unspecified (the recording's owner decides)"


def add_recording_arguments(convert: argparse.ArgumentParser) -> None:
    """The flags ``convert`` takes for ROS bags and MCAP recordings."""
    ros = convert.add_argument_group("ROS bags and MCAP recordings (see: tour probe)")
    ros.add_argument("--scan-topic", help="sensor_msgs/LaserScan topic (default: the only one)")
    ros.add_argument(
        "--odom-topic", help="nav_msgs/Odometry topic (default: the only one, else tf)"
    )
    ros.add_argument(
        "--utterance-topic",
        help="std_msgs/String topic of the guide's words (default: the only one)",
    )
    ros.add_argument(
        "--truth-topic", help="PoseStamped / PoseWithCovarianceStamped / Odometry reference poses"
    )
    ros.add_argument(
        "--base-frame", help="robot base frame when odometry comes from tf (default: base_link)"
    )
    ros.add_argument(
        "--laser-mount",
        nargs=3,
        type=float,
        metavar=("X", "Y", "THETA"),
        help="the laser's pose on the base (m, m, rad) when the recording has no tf for it",
    )
    ros.add_argument("--license", help=f"the tour's license (default: {ROS_LICENSE})")
    out = convert.add_argument_group("tours to MCAP (OUT.mcap)")
    out.add_argument(
        "--with-map",
        action="store_true",
        help="replay the tour first and add the top particle's graph, labels and occupancy grid",
    )
    out.add_argument("--particles", type=int, default=10, help="particles of that replay")


def reader_options(args: argparse.Namespace) -> dict:
    """``convert_log`` options for the input: CARMEN's, or the ROS topics, frames, license."""
    from core.tours.format import Pose2
    from core.tours.log_readers.ros_recordings import is_recording

    if not is_recording(args.input):
        return {"skip_malformed": args.skip_malformed}
    options: dict = {name: getattr(args, name) for name in ROS_FLAGS if getattr(args, name)}
    if args.laser_mount:
        x, y, theta = args.laser_mount
        options["laser_mount"] = Pose2(x=x, y=y, theta=theta)
    return options | {"license": args.license or ROS_LICENSE, "attribution": None}


def convert_mcap(args: argparse.Namespace) -> int | None:
    """A tour to MCAP (OUT.mcap), or an MCAP this project exported back to a tour; None when
    the conversion is of another kind."""
    from core.formats.mcap_export import export_tour_mcap, is_tour_mcap, tour_from_mcap
    from core.tours.log_readers.ros_recordings import is_recording
    from core.tours.samples import resolve_tour

    if args.output.endswith(".mcap") and not is_recording(args.input):
        tour = resolve_tour(args.input)
        layers = replay_layers(tour, args.particles) if args.with_map else None
        counts = export_tour_mcap(tour, args.output, layers)
        print(f"wrote {args.output}")
        for topic, count in sorted(counts.items()):
            print(f"{topic}: {count}")
        return 0
    if args.input.endswith(".mcap") and is_tour_mcap(args.input):
        written = tour_from_mcap(args.input, args.output)
        print(f"wrote {args.output} ({written} messages, the tour as exported)")
        return 0
    return None


def format_probe(probe: Probe) -> str:
    """What ``tour probe`` prints: the topics as a table, then the flags to convert with."""
    from core.formats.mcap_export import is_tour_mcap

    rows = [f"{probe.path}: {probe.kind}, {len(probe.topics)} topics"]
    width = max((len(t.name) for t in probe.topics), default=5)
    rows.append(f"  {'topic':{width}}  {'messages':>8}  encoding  type")
    for t in probe.topics:
        rows.append(f"  {t.name:{width}}  {t.count:8d}  {t.encoding:8}  {t.msgtype}")
    if probe.kind == "MCAP file" and is_tour_mcap(probe.path):
        rows.append(
            f"a tour exported by semantic-maps: semantic-maps convert {probe.path} OUT.jsonl.gz"
        )
    elif any(flag.startswith("--scan-topic") for flag in probe.flags):
        rows.append(
            f"convert with: semantic-maps convert {probe.path} OUT.jsonl.gz "
            + " ".join(probe.flags)
        )
    else:
        rows.append("no sensor_msgs/LaserScan topic: this recording cannot become a tour")
    return "\n".join(rows)


def replay_layers(tour: Path, particles: int) -> MapLayers:
    """Replay a tour and take what its top particle mapped, as MCAP map layers."""
    from core.config import EngineConfig
    from core.evaluation.replay import replay
    from core.formats.mcap_export import MapLayers
    from core.mapping.occupancy import occupancy_grid

    result = replay(tour, EngineConfig(particles=particles))
    top = result.snapshot.top
    local_maps = [node.local_map for node in result.engine.nodes[: len(top.nodes)]]
    return MapLayers(
        t_s=max((node.t for node in top.nodes), default=0.0),
        T_map_nodes=top.poses(),
        edges=[(edge.i, edge.j, edge.kind) for edge in top.edges],
        labels=top.most_likely_labels(),
        grid=occupancy_grid(top.poses(), local_maps),
    )
