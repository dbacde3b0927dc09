"""ROS 1 bags, ROS 2 bags (sqlite3 and MCAP storage) and MCAP files written by the real
writers (rosbags, mcap) from a sample tour, read back through ``convert_log``."""

from __future__ import annotations

import itertools
import math
from collections import Counter
from pathlib import Path

import pytest
from rosbags.rosbag1 import Writer as Ros1Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from core.errors import TourFormatError
from core.tours.format import LaserGeometry, Pose2
from core.tours.io import TourReader, write_tour
from core.tours.log_readers import convert_log, read_log
from core.tours.log_readers.ros_messages import TF_MESSAGE
from core.tours.log_readers.ros_recording_writer import (
    TF_STATIC_TOPIC,
    RosMessageFactory,
    ros_records,
    write_ros1_bag,
    write_ros2_bag,
    write_ros_mcap,
)
from core.tours.samples import resolve_tour

WRITERS = {
    "ros1.bag": write_ros1_bag,
    "ros2_sqlite3": lambda tour, out, **kw: write_ros2_bag(tour, out, "sqlite3", **kw),
    "ros2_mcap": lambda tour, out, **kw: write_ros2_bag(tour, out, "mcap", **kw),
    "plain.mcap": write_ros_mcap,
    "ros1.mcap": lambda tour, out, **kw: write_ros_mcap(tour, out, "ros1", **kw),
}
TOPICS = {"utterance_topic": "/speech", "truth_topic": "/ground_truth"}


def tour_prefix(folder: Path, name: str, count: int, mount: Pose2 | None = None) -> Path:
    """The first ``count`` messages of a sample tour (its laser moved to ``mount``)."""
    with TourReader(resolve_tour(name)) as reader:
        header = reader.header
        if mount is not None:
            header = header.model_copy(
                update={"laser": header.laser.model_copy(update={"mount": mount})}
            )
        path = folder / f"{name}_{count}.jsonl"
        write_tour(path, header, itertools.islice(reader, count))
    return path


def messages(path: Path) -> tuple:
    with TourReader(path) as reader:
        return reader.header, list(reader)


@pytest.fixture(scope="module")
def stata(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tour_prefix(tmp_path_factory.mktemp("stata"), "stata_floor1", 1200)


def assert_same_messages(original: list, converted: list) -> None:
    assert len(converted) == len(original)
    for before, after in zip(original, converted, strict=True):
        assert after.type == before.type
        assert after.t == pytest.approx(before.t, abs=1e-9)
        if before.type == "scan":
            assert after.ranges == before.ranges  # float32 in ROS, rounded to 0.1 mm back
        elif before.type in ("odometry", "true_pose"):
            assert (after.x, after.y) == pytest.approx((before.x, before.y), abs=1e-9)
            assert math.remainder(after.theta - before.theta, math.tau) == pytest.approx(
                0, abs=1e-9
            )
        elif before.type == "utterance":
            assert (after.text, after.source) == (before.text, "speech")


@pytest.mark.parametrize("kind", list(WRITERS))
def test_a_tour_survives_the_round_trip(kind: str, stata: Path, tmp_path: Path) -> None:
    recording = tmp_path / kind
    written = WRITERS[kind](stata, recording)
    header, original = messages(stata)
    assert written == len(original) + 1  # and one /tf_static
    report = convert_log(recording, tmp_path / "back.jsonl", **TOPICS)
    back_header, converted = messages(tmp_path / "back.jsonl")
    assert_same_messages(original, converted)
    counts = Counter(m.type for m in original)
    assert (report.scans, report.odometry, report.utterances, report.true_poses) == (
        counts["scan"],
        counts["odometry"],
        counts["utterance"],
        counts["true_pose"],
    )
    assert back_header.laser.matches(header.laser, tolerance=1e-6)  # float32 angles
    assert "scans /scan" in back_header.provenance.notes


def test_odometry_from_tf_and_an_off_centre_laser_from_tf_static(tmp_path: Path) -> None:
    mount = Pose2(x=0.31, y=-0.12, theta=0.05)
    tour = tour_prefix(tmp_path, "aces", 600, mount)
    write_ros2_bag(tour, tmp_path / "bag", "sqlite3", odometry_on="tf")
    header, stream = read_log(tmp_path / "bag")
    converted = list(stream)
    _, original = messages(tour)
    assert header.laser.mount.x == pytest.approx(0.31, abs=1e-12)
    assert header.laser.mount.y == pytest.approx(-0.12, abs=1e-12)
    assert header.laser.mount.theta == pytest.approx(0.05, abs=1e-12)
    assert "odometry from tf" in header.provenance.notes
    assert_same_messages([m for m in original if m.type != "true_relation"], converted)


def test_a_scan_with_its_own_mount_gets_its_own_frame_and_geometry(tmp_path: Path) -> None:
    tour = tour_prefix(tmp_path, "aces", 40)
    header, original = messages(tour)
    other = header.laser.model_copy(update={"mount": Pose2(x=-0.2, y=0.0, theta=math.pi)})
    scans = [k for k, m in enumerate(original) if m.type == "scan"]
    original[scans[3]] = original[scans[3]].model_copy(update={"laser": other})
    write_tour(tmp_path / "two.jsonl", header, original)
    write_ros1_bag(tmp_path / "two.jsonl", tmp_path / "two.bag")
    _, stream = read_log(tmp_path / "two.bag")
    converted = [m for m in stream if m.type == "scan"]
    own = [m.laser for m in converted if m.laser is not None]
    assert len(own) == 1 and own[0].mount.x == pytest.approx(-0.2)
    assert abs(own[0].mount.theta) == pytest.approx(math.pi)
    assert stream.stats.own_geometry_scans == 1


def _bag_without(tour: Path, out: Path, drop: str, corrupt_scan: int | None = None) -> None:
    """A ROS 1 bag of the tour without topic ``drop``; scan ``corrupt_scan`` cut short."""
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", TF_MESSAGE))
    factory = RosMessageFactory(store, ros1=True)
    with TourReader(tour) as reader, Ros1Writer(out) as writer:
        connections: dict = {}
        scans = 0
        for record in ros_records(reader.header, reader, factory):
            if record.topic == drop:
                continue
            if record.topic not in connections:
                connections[record.topic] = writer.add_connection(
                    record.topic, record.msgtype, typestore=store
                )
            data = bytes(store.serialize_ros1(record.msg, record.msgtype))
            if record.topic == "/scan":
                data = data[:40] if scans == corrupt_scan else data
                scans += 1
            writer.write(connections[record.topic], record.time_ns, data)


def test_a_bag_without_tf_for_the_laser_says_so_and_takes_a_given_mount(tmp_path: Path) -> None:
    tour = tour_prefix(tmp_path, "aces", 30)
    _bag_without(tour, tmp_path / "no_tf.bag", drop=TF_STATIC_TOPIC)
    with pytest.raises(TourFormatError, match=r"no transform from 'base_link' to the laser frame"):
        read_log(tmp_path / "no_tf.bag")
    header, _ = read_log(tmp_path / "no_tf.bag", laser_mount=Pose2(x=0.1, y=0.0, theta=0.0))
    assert header.laser.mount.x == 0.1


def test_a_message_that_does_not_decode_is_named_by_topic_and_index(tmp_path: Path) -> None:
    tour = tour_prefix(tmp_path, "aces", 30)
    _bag_without(tour, tmp_path / "bad.bag", drop="", corrupt_scan=5)
    _, stream = read_log(tmp_path / "bad.bag")
    with pytest.raises(TourFormatError, match=r"bad.bag: topic /scan message 5 \(sensor_msgs"):
        list(stream)


def test_topic_flags_are_checked_against_the_recording(stata: Path, tmp_path: Path) -> None:
    write_ros_mcap(stata, tmp_path / "t.mcap")
    with pytest.raises(TourFormatError, match=r"--scan-topic /laser: no such topic; topics: "):
        read_log(tmp_path / "t.mcap", scan_topic="/laser")
    with pytest.raises(TourFormatError, match=r"--utterance-topic /odom: its messages are nav_m"):
        read_log(tmp_path / "t.mcap", utterance_topic="/odom")
    header, stream = read_log(tmp_path / "t.mcap")  # no flags: truth is never guessed
    kinds = Counter(m.type for m in stream)
    assert kinds["true_pose"] == 0 and kinds["utterance"] > 0  # the only String topic
    assert isinstance(header.laser, LaserGeometry)


def test_an_mcap_message_that_does_not_decode_is_named_too(tmp_path: Path) -> None:
    from mcap.writer import Writer

    store = get_typestore(Stores.ROS2_HUMBLE)
    text, _ = store.generate_msgdef("sensor_msgs/msg/LaserScan", ros_version=2)
    with (tmp_path / "bad.mcap").open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="ros2", library="test")
        schema = writer.register_schema("sensor_msgs/msg/LaserScan", "ros2msg", text.encode())
        channel = writer.register_channel("/front_scan", "cdr", schema)
        writer.add_message(channel, 1, b"\x00\x01\x00\x00\x07", 1)  # a CDR header, then nothing
        writer.finish()
    with pytest.raises(TourFormatError, match=r"bad.mcap: topic /front_scan message 0 \(sensor"):
        read_log(tmp_path / "bad.mcap")
