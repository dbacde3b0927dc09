"""Tours (and a replay's map) exported as MCAP: read back with mcap's reader, every Foxglove
message rebuilt with the foxglove-sdk's own message classes, and the tour recovered exactly.

No MCAP viewer (Foxglove app, mcap CLI) is available here; the check that a viewer would
accept the messages is that foxglove-sdk's typed classes take every field they carry.
"""

from __future__ import annotations

import base64
import itertools
import json
from collections import Counter
from pathlib import Path

import foxglove.messages as fm
import numpy as np
import pytest
from mcap.reader import make_reader

from app.cli.main import main
from core.formats.mcap_export import MapLayers, export_tour_mcap, is_tour_mcap, tour_from_mcap
from core.mapping.occupancy import OccupancyGrid
from core.tours.io import TourReader, write_tour
from core.tours.samples import resolve_tour

NESTED = {
    "timestamp": fm.Timestamp,
    "lifetime": fm.Duration,
    "pose": fm.Pose,
    "position": fm.Vector3,
    "orientation": fm.Quaternion,
    "translation": fm.Vector3,
    "rotation": fm.Quaternion,
    "size": fm.Vector3,
    "color": fm.Color,
    "cell_size": fm.Vector2,
    "points": fm.Point3,
    "poses": fm.Pose,
    "transforms": fm.FrameTransform,
    "fields": fm.PackedElementField,
    "entities": fm.SceneEntity,
    "spheres": fm.SpherePrimitive,
    "lines": fm.LinePrimitive,
    "texts": fm.TextPrimitive,
}
ENUMS = {
    ("Log", "level"): fm.LogLevel,
    ("LinePrimitive", "type"): fm.LinePrimitiveLineType,
    ("PackedElementField", "type"): fm.PackedElementFieldNumericType,
}


def _enum(kind: type, value: int) -> object:
    members = [getattr(kind, name) for name in dir(kind) if name[0].isupper()]
    return next(member for member in members if int(member) == value)


def build(cls: type, data: dict) -> object:
    """A foxglove-sdk message from a JSON message (TypeError on a field it does not have)."""
    fields = {}
    for key, value in data.items():
        if (cls.__name__, key) in ENUMS:
            value = _enum(ENUMS[cls.__name__, key], value)
        elif key == "data":
            value = base64.b64decode(value)
        elif key in NESTED and isinstance(value, list):
            value = [build(NESTED[key], item) for item in value]
        elif key in NESTED:
            value = build(NESTED[key], value)
        fields[key] = value
    return cls(**fields)


def read_mcap(path: Path) -> tuple[dict[str, str], Counter, dict[str, list[dict]]]:
    """(schema per topic, messages per topic, JSON messages of each Foxglove topic)."""
    schemas, counts, bodies = {}, Counter(), {}
    with path.open("rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages():
            schemas[channel.topic] = schema.name
            counts[channel.topic] += 1
            assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
            if schema.name.startswith("foxglove."):
                bodies.setdefault(channel.topic, []).append(json.loads(message.data))
    return schemas, counts, bodies


@pytest.fixture(scope="module")
def tour(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("mcap") / "stata.jsonl"
    with TourReader(resolve_tour("stata_floor1")) as reader:
        write_tour(path, reader.header, itertools.islice(reader, 2000))
    return path


def layers() -> MapLayers:
    cells = np.full((4, 5), -1, dtype=np.int8)
    cells[1:3, 1:4] = 0
    cells[0, :] = 100
    return MapLayers(
        t_s=99.0,
        T_map_nodes=np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.5], [2.0, 2.0, 1.0]]),
        edges=[(0, 1, "temporal"), (1, 2, "temporal"), (0, 2, "semantic")],
        labels=["lobby", None, "gym"],
        grid=OccupancyGrid(cells, 0.1, (-0.2, -0.1)),
    )


def test_export_names_foxglove_schemas_and_their_messages_fit_them(tour: Path, tmp_path: Path):
    out = tmp_path / "t.mcap"
    counts = export_tour_mcap(tour, out, layers())
    schemas, read, bodies = read_mcap(out)
    assert read == counts
    assert schemas == {
        "/semantic_maps/tour": "semantic_maps.TourMessage",
        "/scan": "foxglove.LaserScan",
        "/tf": "foxglove.FrameTransforms",
        "/odom": "foxglove.PoseInFrame",
        "/true_pose": "foxglove.PoseInFrame",
        "/utterance": "foxglove.Log",
        "/map/grid": "foxglove.Grid",
        "/map/graph": "foxglove.SceneUpdate",
        "/map/nodes": "foxglove.PosesInFrame",
    }
    with TourReader(tour) as reader:
        types = Counter(m.type for m in reader)
    assert read["/semantic_maps/tour"] == sum(types.values())
    assert (read["/scan"], read["/odom"], read["/utterance"]) == (
        types["scan"],
        types["odometry"],
        types["utterance"],
    )
    assert read["/tf"] == types["odometry"] + 1  # and the laser's mount once
    for topic, messages in bodies.items():
        cls = getattr(fm, schemas[topic].removeprefix("foxglove."))
        for body in messages[:50]:
            build(cls, body)  # raises on a field the real schema lacks


def test_exported_map_layers_carry_the_grid_graph_and_labels(tour: Path, tmp_path: Path):
    export_tour_mcap(tour, tmp_path / "t.mcap", layers())
    _, _, bodies = read_mcap(tmp_path / "t.mcap")
    (grid,) = bodies["/map/grid"]
    cells = np.frombuffer(base64.b64decode(grid["data"]), dtype=np.int8).reshape(4, 5)
    assert np.array_equal(cells, layers().grid.cells) and grid["column_count"] == 5
    ((entity,),) = [update["entities"] for update in bodies["/map/graph"]]
    assert [text["text"] for text in entity["texts"]] == ["lobby", "gym"]
    assert len(entity["spheres"]) == 3
    kinds = {len(line["points"]) for line in entity["lines"]}
    assert kinds == {4, 2}  # two temporal edges, one semantic edge: two points each
    assert len(bodies["/map/nodes"][0]["poses"]) == 3


def test_the_tour_comes_back_from_its_mcap_unchanged(tour: Path, tmp_path: Path):
    export_tour_mcap(tour, tmp_path / "t.mcap")
    assert is_tour_mcap(tmp_path / "t.mcap")
    written = tour_from_mcap(tmp_path / "t.mcap", tmp_path / "back.jsonl")
    assert written == 2000
    assert (tmp_path / "back.jsonl").read_bytes() == tour.read_bytes()


def test_convert_writes_mcap_and_reads_it_back(tour: Path, tmp_path: Path, capsys):
    assert main(["convert", str(tour), str(tmp_path / "t.mcap")]) == 0
    assert "/scan: " in capsys.readouterr().out
    assert main(["convert", str(tmp_path / "t.mcap"), str(tmp_path / "back.jsonl.gz")]) == 0
    with TourReader(tmp_path / "back.jsonl.gz") as back, TourReader(tour) as original:
        assert back.header == original.header
        assert list(back) == list(original)


def test_convert_with_map_adds_the_replayed_top_particle(tour: Path, tmp_path: Path, capsys):
    out = tmp_path / "mapped.mcap"
    assert main(["convert", str(tour), str(out), "--with-map", "--particles", "3"]) == 0
    _, counts, bodies = read_mcap(out)
    assert counts["/map/grid"] == counts["/map/graph"] == counts["/map/nodes"] == 1
    (grid,) = bodies["/map/grid"]
    cells = np.frombuffer(base64.b64decode(grid["data"]), dtype=np.int8)
    assert set(np.unique(cells)) <= {-1, 0, 100} and (cells == 100).sum() > 100
    assert len(cells) % grid["column_count"] == 0
    nodes = bodies["/map/nodes"][0]["poses"]
    ((entity,),) = [update["entities"] for update in bodies["/map/graph"]]
    assert len(entity["spheres"]) == len(nodes) >= 10
    assert {text["text"] for text in entity["texts"]} >= {"elevator lobby"}
    assert main(["tour", "probe", str(out)]) == 0
    assert capsys.readouterr().out.splitlines()[-1].startswith("a tour exported by semantic-maps")
