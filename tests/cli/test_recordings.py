"""``tour probe`` and ``convert`` of ROS recordings from the command line."""

from __future__ import annotations

import itertools
from collections import Counter
from pathlib import Path

import pytest

from app.cli.main import main
from core.tours.io import TourReader, write_tour
from core.tours.log_readers.ros_recording_writer import write_ros1_bag, write_ros2_bag
from core.tours.samples import resolve_tour


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("cli")
    with TourReader(resolve_tour("stata_floor1")) as reader:
        write_tour(folder / "t.jsonl", reader.header, itertools.islice(reader, 400))
    write_ros2_bag(folder / "t.jsonl", folder / "bag", "sqlite3")
    write_ros1_bag(folder / "t.jsonl", folder / "t.bag")
    return folder / "bag"


def test_probe_lists_topics_and_suggests_the_flags(bag: Path, capsys) -> None:
    with TourReader(bag.parent / "t.jsonl") as reader:
        counts = Counter(message.type for message in reader)
    assert main(["tour", "probe", str(bag)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"{bag}: ROS 2 bag (sqlite3 storage), 5 topics"
    rows = {line.split()[0]: line.split()[1:] for line in lines[2:-1]}
    assert rows["/scan"] == [str(counts["scan"]), "cdr", "sensor_msgs/msg/LaserScan"]
    assert rows["/odom"] == [str(counts["odometry"]), "cdr", "nav_msgs/msg/Odometry"]
    assert rows["/speech"] == [str(counts["utterance"]), "cdr", "std_msgs/msg/String"]
    assert rows["/tf_static"] == ["1", "cdr", "tf2_msgs/msg/TFMessage"]
    assert lines[-1] == (
        f"convert with: semantic-maps convert {bag} OUT.jsonl.gz --scan-topic /scan "
        "--odom-topic /odom --utterance-topic /speech --truth-topic /ground_truth"
    )


def test_convert_takes_the_topic_flags(bag: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "t.jsonl.gz"
    argv = ["convert", str(bag.parent / "t.bag"), str(out), "--truth-topic", "/ground_truth"]
    assert main([*argv, "--laser-mount", "0.2", "0", "0", "--name", "robot"]) == 0
    text = capsys.readouterr().out.splitlines()
    with TourReader(bag.parent / "t.jsonl") as reader:
        counts = Counter(message.type for message in reader)
    assert f"scans: {counts['scan']}" in text and f"utterances: {counts['utterance']}" in text
    assert f"true poses: {counts['true_pose']}" in text
    with TourReader(out) as reader:
        assert reader.header.name == "robot" and reader.header.laser.mount.x == 0.2
        assert reader.header.license.startswith("unspecified")
        assert reader.header.provenance.source == "converted from ROS 1 bag"


def test_a_wrong_topic_is_one_line_and_exit_status_2(bag: Path, tmp_path: Path, capsys) -> None:
    code = main(["convert", str(bag), str(tmp_path / "t.jsonl"), "--scan-topic", "/nope"])
    assert code == 2
    error = capsys.readouterr().err
    assert error.startswith(f"semantic-maps: error: {bag}: --scan-topic /nope: no such topic")
    assert error.count("\n") == 1
