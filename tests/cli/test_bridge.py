"""The live bridge against a real Foxglove WebSocket server (foxglove-sdk) publishing CDR
LaserScan, Odometry, String and tf_static from a sample tour, into a real ``semantic-maps
serve`` subprocess: the live session's final map is the map a replay of the same data makes.
"""

from __future__ import annotations

import asyncio
import itertools
import threading
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import foxglove
import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from app.cli.bridge import format_report
from app.clients.bridge import Bridge, BridgeOptions, BridgeReport
from app.clients.session_link import SessionLink
from core.config import EngineConfig
from core.evaluation.replay import replay
from core.tours.io import TourReader, write_tour
from core.tours.log_readers import convert_log
from core.tours.log_readers.ros_recording_writer import (
    TRUTH_TOPIC,
    RosMessageFactory,
    RosRecord,
    ros_records,
    write_ros_mcap,
)
from core.tours.samples import resolve_tour
from tests.benchmarks.served_tour import ServedTour, free_port, http_json, serve_tour

PARTICLES, SEED, MESSAGES = 3, 0, 1500


class Robot:
    """A foxglove-sdk WebSocket server with one CDR channel per ROS topic of a tour."""

    def __init__(self, records: list[RosRecord], port: int = 0) -> None:
        store = get_typestore(Stores.ROS2_HUMBLE)
        self.store, self.records = store, records
        self.context = foxglove.Context()
        self.server = self._start(port)
        self.channels = {}
        for record in records:
            if record.topic not in self.channels:
                text, _ = store.generate_msgdef(record.msgtype, ros_version=2)
                schema = foxglove.Schema(
                    name=record.msgtype, encoding="ros2msg", data=text.encode()
                )
                self.channels[record.topic] = foxglove.Channel(
                    record.topic, message_encoding="cdr", schema=schema, context=self.context
                )

    def _start(self, port: int, timeout_s: float = 20.0) -> foxglove.WebSocketServer:
        """The server on ``port`` (0: any); a port just given up may take a moment to free."""
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                return foxglove.start_server(
                    port=port, context=self.context, message_backlog_size=100_000
                )
            except RuntimeError as error:
                if "in use" not in str(error) or time.monotonic() > deadline:
                    raise
                time.sleep(0.2)

    @property
    def url(self) -> str:
        return f"ws://127.0.0.1:{self.server.port}"

    def publish(self, subscribed: set[str], timeout_s: float = 30.0) -> None:
        """Wait for the bridge to subscribe to ``subscribed``, then publish every record."""
        deadline = time.monotonic() + timeout_s
        while not all(self.channels[t].has_sinks() for t in subscribed):
            assert time.monotonic() < deadline, "the bridge never subscribed"
            time.sleep(0.05)
        for k, record in enumerate(self.records):
            data = bytes(self.store.serialize_cdr(record.msg, record.msgtype))
            self.channels[record.topic].log(data, log_time=record.time_ns)
            if k % 200 == 0:
                time.sleep(0.01)  # a robot publishes over time, not all in one burst


@pytest.fixture(scope="module")
def tour(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("bridge") / "stata.jsonl"
    with TourReader(resolve_tour("stata_floor1")) as reader:
        write_tour(path, reader.header, itertools.islice(reader, MESSAGES))
    return path


def robot_records(tour: Path) -> list[RosRecord]:
    factory = RosMessageFactory(get_typestore(Stores.ROS2_HUMBLE), ros1=False)
    with TourReader(tour) as reader:
        return [r for r in ros_records(reader.header, reader, factory) if r.topic != TRUTH_TOPIC]


SUBSCRIBED = {"/scan", "/odom", "/speech", "/tf_static"}


class BridgeThread:
    """The bridge running in its own thread and event loop, as the CLI runs it."""

    def __init__(self, options: BridgeOptions) -> None:
        self.bridge = Bridge(options)
        self.result: dict = {}
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        self.result["report"] = asyncio.run(self.bridge.run())

    def wait_converted(self, count: int, timeout_s: float = 120) -> None:
        deadline = time.monotonic() + timeout_s
        while sum(self.bridge.report.stats.messages.values()) < count:
            assert time.monotonic() < deadline, self.bridge.report
            time.sleep(0.05)

    def report(self) -> BridgeReport:
        self.thread.join(60)
        return self.result["report"]


def converted(records: list[RosRecord]) -> int:
    """How many tour messages the bridge makes of these records (tf_static makes none)."""
    return sum(r.topic in ("/scan", "/odom", "/speech") for r in records)


def close_replay(session_url: str) -> None:
    """Delete the replay session ``serve`` starts with."""
    request = urllib.request.Request(session_url, method="DELETE")
    with urllib.request.urlopen(request, timeout=30) as response:
        assert response.status == 204


def wait_finished(api: str, session_id: str, timeout_s: float = 300) -> dict:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        info = http_json("GET", f"{api}/api/sessions/{session_id}")
        if info["state"] in ("finished", "failed"):
            return info
        time.sleep(0.5)
    raise AssertionError(f"session {session_id} did not finish: {info}")


@pytest.fixture(scope="module")
def served() -> Iterator[ServedTour]:
    with serve_tour(particles=PARTICLES) as served:
        close_replay(served.session_url)  # only the sessions these tests make work
        yield served


@pytest.fixture(scope="module")
def reference(tour: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    """The same data through a ROS 2 MCAP file and convert, replayed with the session's config."""
    folder = tmp_path_factory.mktemp("reference")
    write_ros_mcap(tour, folder / "same.mcap")
    convert_log(folder / "same.mcap", folder / "same.jsonl", utterance_topic="/speech")
    replayed = replay(folder / "same.jsonl", EngineConfig(particles=PARTICLES, seed=SEED))
    with TourReader(folder / "same.jsonl") as reader:
        return {"top": replayed.snapshot.top, "header": reader.header, "messages": list(reader)}


def assert_maps_like_the_replay(api: str, session_id: str, reference: dict) -> None:
    live = http_json("GET", f"{api}/api/sessions/{session_id}/snapshot")
    top, live_top = reference["top"], live["particles"][live["top_particle"]]
    assert len(live_top["nodes"]) == len(top.nodes) >= 20
    live_poses = np.array([node["pose"] for node in live_top["nodes"]])
    assert np.allclose(live_poses, top.poses(), atol=1e-9)
    assert sorted((e["i"], e["j"], e["kind"]) for e in live_top["edges"]) == sorted(
        (e.i, e.j, e.kind) for e in top.edges
    )


def options(robot: Robot, served: ServedTour, **kw: object) -> BridgeOptions:
    return BridgeOptions(
        robot_url=robot.url,
        server_url=served.api,
        topics={"utterance_topic": "/speech"},
        particles=PARTICLES,
        seed=SEED,
        **kw,  # type: ignore[arg-type]
    )


def test_live_session_from_the_bridge_maps_like_a_replay(
    tour: Path, served: ServedTour, reference: dict
) -> None:
    records = robot_records(tour)
    robot = Robot(records)
    running = BridgeThread(options(robot, served, once=True))
    robot.publish(SUBSCRIBED)
    running.wait_converted(converted(records))
    robot.server.stop()
    report = running.report()
    expected = converted(records)
    assert report.errors == [] and report.scans_before_mount == 0
    assert report.sent == expected and report.robot_connections == 1
    info = wait_finished(served.api, report.session_id)
    assert info["state"] == "finished" and info["message_index"] == expected
    assert_maps_like_the_replay(served.api, report.session_id, reference)
    assert f"session {report.session_id}: sent {expected} messages" in format_report(report)


def test_the_bridge_joins_a_session_and_reconnects_to_a_robot_that_comes_back(
    tour: Path, served: ServedTour, reference: dict
) -> None:
    records = robot_records(tour)
    half = len(records) // 2
    first = Robot(records[:half])
    # joining a session made beforehand: every scan then carries its own layout
    made = asyncio.run(SessionLink(served.api).create(reference["header"], PARTICLES, SEED))
    running = BridgeThread(options(first, served, retry_s=0.2, session_id=made))
    try:
        report = reconnect(running, first, records, half)
    finally:
        running.bridge.stop()  # a failure above must not leave the bridge retrying
    assert report.robot_connections == 2 and report.errors == [] and report.session_id == made
    assert report.sent == converted(records)
    info = wait_finished(served.api, report.session_id)
    assert info["message_index"] == converted(records)
    assert_maps_like_the_replay(served.api, report.session_id, reference)


def reconnect(running: BridgeThread, first: Robot, records: list, half: int) -> BridgeReport:
    """The robot publishes half, goes away, comes back on its port with the rest."""
    first.publish(SUBSCRIBED)
    running.wait_converted(converted(records[:half]))
    port = first.server.port
    first.server.stop()  # the robot goes away mid-tour ...
    second = Robot(records[:1] + records[half:], port=port)  # ... and comes back, tf_static first
    second.publish(SUBSCRIBED)
    running.wait_converted(converted(records))
    running.bridge.stop()
    second.server.stop()
    return running.report()


def test_a_dropped_session_socket_resumes_without_loss_or_duplicates(
    served: ServedTour, reference: dict
) -> None:
    messages = [m for m in reference["messages"] if m.type in ("scan", "odometry", "utterance")]

    async def stream() -> SessionLink:
        link = SessionLink(served.api, retry_s=0.2)
        await link.create(reference["header"], PARTICLES, SEED)
        await link.connect()
        for k, message in enumerate(messages):
            if k == len(messages) // 2:
                await link._ws.close()  # the socket drops under the link  # type: ignore[union-attr]
            await link.send(message)
        await link.finish()
        await link.close()
        return link

    link = asyncio.run(stream())
    assert link.reconnects == 1 and link.errors == []
    info = wait_finished(served.api, str(link.session_id))
    assert info["message_index"] == len(messages)  # none lost, none twice
    assert_maps_like_the_replay(served.api, str(link.session_id), reference)


def test_an_unreachable_robot_is_one_line_and_exit_status_2(capsys) -> None:
    from app.cli.main import main

    port = free_port()
    code = main(["bridge", f"ws://127.0.0.1:{port}", "--url", "http://127.0.0.1:9", "--once"])
    assert code == 2
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert error.startswith(
        f"semantic-maps: error: cannot reach the robot at ws://127.0.0.1:{port}"
    )
