"""A sample tour written as each kind of ROS recording, converted back, maps as the tour does.

ROS keeps a LaserScan's angles as float32, so the converted tour's beam angles differ from
the original's by up to 1e-7 rad; the engine sees that (ATE moves by about 2 cm on this
prefix). The converted tour therefore replays to exactly the metrics of the original with
its header's laser rounded to float32, and to nearly those of the original itself.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from core.config import EngineConfig
from core.evaluation.replay import ReplayResult, replay
from core.tours.io import TourReader, write_tour
from core.tours.log_readers import convert_log
from tests.tours.log_readers.test_ros_bags import TOPICS, WRITERS, tour_prefix

CONFIG = EngineConfig(particles=3, seed=7)


def as_float32(path: Path, out: Path) -> Path:
    """The tour with its header laser's angles and limits as a LaserScan holds them."""
    with TourReader(path) as reader:
        laser = reader.header.laser
        rounded = {
            name: float(np.float32(getattr(laser, name)))
            for name in ("angle_min", "angle_increment", "range_min", "range_max")
        }
        header = reader.header.model_copy(update={"laser": laser.model_copy(update=rounded)})
        write_tour(out, header, list(reader))
    return out


@pytest.fixture(scope="module")
def originals(tmp_path_factory: pytest.TempPathFactory) -> dict:
    folder = tmp_path_factory.mktemp("replay")
    tour = tour_prefix(folder, "stata_floor1", 3000)
    return {
        "tour": tour,
        "original": replay(tour, CONFIG),
        "float32": replay(as_float32(tour, folder / "f32.jsonl"), CONFIG),
    }


def headline(result: ReplayResult) -> dict:
    metrics = result.metrics
    return {
        "nodes": len(result.snapshot.top.nodes),
        "edges": len(result.snapshot.top.edges),
        "topology_mass": metrics["topology_mass"],
        "ate_rmse_m": metrics["ate_rmse_m"],
        "mean_path_length_m": metrics["mean_path_length_m"],
    }


@pytest.mark.parametrize("kind", list(WRITERS))
def test_converted_recording_replays_to_the_tour_metrics(
    kind: str, originals: dict, tmp_path: Path
) -> None:
    WRITERS[kind](originals["tour"], tmp_path / kind)
    convert_log(tmp_path / kind, tmp_path / "back.jsonl", node_spacing_m=2.0, **TOPICS)
    result = headline(replay(tmp_path / "back.jsonl", CONFIG))
    exact, original = headline(originals["float32"]), headline(originals["original"])
    assert result == pytest.approx(exact, rel=1e-9, abs=1e-12)
    assert result["nodes"] == original["nodes"] >= 40
    assert result["topology_mass"] == original["topology_mass"]
    assert result["ate_rmse_m"] == pytest.approx(original["ate_rmse_m"], abs=0.05)
