"""``semantic-maps bridge``: a robot's foxglove_bridge streamed into a live session."""

from __future__ import annotations

import argparse
import logging

from app.cli.recordings import ROS_FLAGS


def format_report(report: object) -> str:
    """What the bridge prints when it ends: one fact a line."""
    from app.clients.bridge import BridgeReport

    assert isinstance(report, BridgeReport)
    counts = ", ".join(f"{n} {kind}" for kind, n in sorted(report.stats.messages.items()))
    lines = [
        f"session {report.session_id}: sent {report.sent} messages ({counts or 'none'})",
        f"robot connections: {report.robot_connections}; "
        f"session reconnects: {report.session_reconnects}",
    ]
    if report.scans_before_mount:
        lines.append(f"scans skipped while tf had no laser mount: {report.scans_before_mount}")
    if report.stats.malformed:
        lines.append(f"messages skipped as malformed: {report.stats.malformed}")
    lines += [f"undecodable topic {topic}: {why}" for topic, why in report.undecodable.items()]
    lines += [f"server error: {reason}" for reason in report.errors[:5]]
    return "\n".join(lines)


def _bridge(args: argparse.Namespace) -> int:
    import asyncio  # here, not at the top: every other command starts ~45 ms sooner

    from app.clients.bridge import Bridge, BridgeOptions
    from core.tours.format import Pose2

    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    topics = {name: getattr(args, name) for name in ROS_FLAGS if getattr(args, name)}
    frames = {"base_frame": topics.pop("base_frame")} if "base_frame" in topics else {}
    mount = None
    if args.laser_mount:
        x, y, theta = args.laser_mount
        mount = Pose2(x=x, y=y, theta=theta)
    options = BridgeOptions(
        robot_url=args.robot,
        server_url=args.url,
        session_id=args.session,
        token=args.token,
        topics=topics,
        laser_mount=mount,
        particles=args.particles,
        seed=args.seed,
        name=args.name,
        once=args.once,
        **frames,
    )
    report = asyncio.run(Bridge(options).run())
    print(format_report(report))
    return 1 if report.errors else 0


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Register this group's subcommands."""
    bridge = commands.add_parser(
        "bridge",
        help="stream a robot's foxglove_bridge (Foxglove WebSocket) topics into a live session",
    )
    bridge.add_argument("robot", help="the robot's Foxglove WebSocket, e.g. ws://ROBOT:8765")
    bridge.add_argument("--url", required=True, help="the server, e.g. http://HOST:8000")
    bridge.add_argument("--session", help="a live session's id (default: create one)")
    bridge.add_argument("--token", help="guide token, when the server requires one")
    bridge.add_argument("--scan-topic", help="sensor_msgs/LaserScan topic (default: the only one)")
    bridge.add_argument("--odom-topic", help="nav_msgs/Odometry topic (default: the only one)")
    bridge.add_argument("--utterance-topic", help="std_msgs/String topic of the guide's words")
    bridge.add_argument("--truth-topic", help="reference poses (PoseStamped, Odometry)")
    bridge.add_argument("--base-frame", help="robot base frame (default: odometry's child frame)")
    bridge.add_argument(
        "--laser-mount",
        nargs=3,
        type=float,
        metavar=("X", "Y", "THETA"),
        default=None,
        help="the laser's pose on the base (m, m, rad) when the robot publishes no tf for it",
    )
    bridge.add_argument("--particles", type=int, help="particles of a session it creates")
    bridge.add_argument("--seed", type=int, help="seed of a session it creates")
    bridge.add_argument("--name", default="live", help="name of a session it creates")
    bridge.add_argument(
        "--once", action="store_true", help="end when the robot closes instead of reconnecting"
    )
    bridge.set_defaults(run=_bridge)
