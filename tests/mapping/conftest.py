"""Fixtures shared by the mapping tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from core.config import EngineConfig
from core.mapping.front_end import FrontEnd
from core.mapping.nodes import Node, NodeBuilder
from core.tours.io import TourReader
from core.tours.log_readers.conversion import convert_log

DATA = Path(__file__).parents[1] / "data"


@pytest.fixture(scope="module")
def aces_nodes(tmp_path_factory: pytest.TempPathFactory) -> list[Node]:
    """Nodes every 0.5 m over the real ACES excerpt, placed by the front end: the robot
    drives 1 m, turns about 130 degrees, and drives on."""
    tour = tmp_path_factory.mktemp("aces") / "aces_head.jsonl"
    convert_log(DATA / "aces_head.clf", tour)
    config = EngineConfig()
    with TourReader(tour) as reader:
        front_end = FrontEnd(config.front_end, config.matcher, config.odometry)
        builder = NodeBuilder(reader.header.laser, 0.5, config.local_map_max_range_m, front_end)
        return [node for message in reader for node in builder.feed(message)]
