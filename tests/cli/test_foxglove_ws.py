"""The Foxglove WebSocket client against a real foxglove-sdk server: ROS 1 and CDR channels
decode to the same LaserScan."""

from __future__ import annotations

import asyncio
import itertools
from pathlib import Path

import foxglove
import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from app.clients.foxglove_ws import SUBPROTOCOLS, FoxgloveSubscriber
from core.tours.io import TourReader, write_tour
from core.tours.log_readers.ros_messages import LASER_SCAN
from core.tours.log_readers.ros_recording_writer import RosMessageFactory
from core.tours.samples import resolve_tour
from tests.cli.test_bridge import robot_records


@pytest.fixture
def tour(tmp_path: Path) -> Path:
    path = tmp_path / "stata.jsonl"
    with TourReader(resolve_tour("stata_floor1")) as reader:
        write_tour(path, reader.header, itertools.islice(reader, 40))
    return path


def test_the_subscriber_decodes_ros1_and_cdr_channels(tour: Path) -> None:
    ros1, ros2 = get_typestore(Stores.ROS1_NOETIC), get_typestore(Stores.ROS2_HUMBLE)
    scan = next(r for r in robot_records(tour) if r.topic == "/scan")  # a ROS 2 LaserScan
    with TourReader(tour) as reader:
        header = reader.header
        first = next(m for m in reader if m.type == "scan")
    ros1_scan = RosMessageFactory(ros1, ros1=True).scan(
        first.t, "laser", header.laser, first.ranges
    )
    context = foxglove.Context()
    server = foxglove.start_server(port=0, context=context)
    channels = {}
    # (topic, schema name, schema encoding, definition, message encoding, message bytes)
    for topic, name, schema_encoding, text, encoding, data in [
        (
            "/scan_ros1",
            "sensor_msgs/LaserScan",
            "ros1msg",
            ros1.generate_msgdef(LASER_SCAN, ros_version=1)[0],
            "ros1",
            ros1.serialize_ros1(ros1_scan, LASER_SCAN),
        ),
        (
            "/scan_cdr",
            LASER_SCAN,
            "ros2msg",
            ros2.generate_msgdef(LASER_SCAN, ros_version=2)[0],
            "cdr",
            ros2.serialize_cdr(scan.msg, LASER_SCAN),
        ),
    ]:
        schema = foxglove.Schema(name=name, encoding=schema_encoding, data=text.encode())
        channel = foxglove.Channel(topic, message_encoding=encoding, schema=schema, context=context)
        channels[topic] = (channel, bytes(data))

    async def receive() -> list:
        import websockets

        subscriber = FoxgloveSubscriber(lambda topics: set(topics))
        got = []
        async with websockets.connect(
            f"ws://127.0.0.1:{server.port}", subprotocols=SUBPROTOCOLS
        ) as ws:
            stream = subscriber.messages(ws)

            async def publish() -> None:
                while not all(c.has_sinks() for c, _ in channels.values()):
                    await asyncio.sleep(0.02)
                for channel, data in channels.values():
                    channel.log(data, log_time=scan.time_ns)

            publishing = asyncio.create_task(publish())
            async for message in stream:
                got.append(message)
                if len(got) == 2:
                    break
            await publishing
        return got

    try:
        got = asyncio.run(asyncio.wait_for(receive(), 30))
    finally:
        server.stop()
    assert {m.topic for m in got} == {"/scan_ros1", "/scan_cdr"}
    for message in got:
        assert message.msgtype == LASER_SCAN and message.time_ns == scan.time_ns
        assert np.array_equal(message.msg.ranges, scan.msg.ranges)
        assert message.msg.angle_increment == pytest.approx(scan.msg.angle_increment)
