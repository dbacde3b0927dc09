"""ReplayDriver without a session or a thread: its one collaborator is a Publisher."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from app.session.driver import ReplayDriver
from app.session.protocol import SeekControl, StepControl
from app.session.publisher import Publisher
from app.session.scene import SceneUpdate
from app.session.tour_sources import live_source, upload_source
from core.config import EngineConfig
from core.tours.format import OdometryMessage, ScanMessage, TruePoseMessage
from core.tours.io import TourReader


class RecordingSink:
    def __init__(self) -> None:
        self.updates: list[SceneUpdate] = []

    def publish(self, update: SceneUpdate) -> None:
        self.updates.append(update)


def square_driver(square_tour: Path, sink: RecordingSink) -> ReplayDriver:
    publisher = Publisher("s1", lambda: [sink])
    source = upload_source(square_tour, "square")
    driver = ReplayDriver(publisher, source, EngineConfig(particles=2, seed=0), False, 1.0, False)
    driver.build()
    return driver


def true_poses_of_first(path: Path, count: int) -> list[tuple[float, float, float]]:
    """The true poses among the first ``count`` messages of the tour file."""
    with TourReader(path) as reader:
        messages = [m for _, m in zip(range(count), reader)]
    return [(m.x, m.y, m.theta) for m in messages if isinstance(m, TruePoseMessage)]


def test_truth_holds_the_true_poses_fed_and_a_backward_seek_resets_it(square_tour: Path) -> None:
    sink = RecordingSink()
    driver = square_driver(square_tour, sink)
    driver.handle("control", StepControl(nodes=6))
    far = driver.index
    assert driver.truth.poses == true_poses_of_first(square_tour, far)
    assert len(driver.truth.poses) > 10
    assert driver.truth.times == sorted(driver.truth.times)
    before = driver.truth
    info = driver.handle("control", SeekControl(node=1))
    assert info.nodes == 2 and driver.index < far
    assert driver.truth is not before
    assert driver.truth.poses == true_poses_of_first(square_tour, driver.index)
    assert len(driver.truth.poses) < len(before.poses)


def test_the_scene_true_path_is_the_recorded_truth(square_tour: Path) -> None:
    sink = RecordingSink()
    driver = square_driver(square_tour, sink)
    driver.handle("control", StepControl(nodes=4))
    path = sink.updates[-1].true_path_xy
    assert path.shape == (len(driver.truth.poses), 2)
    # odometry and truth agree on the square walk, so the moved path stays near the truth
    truth_xy = np.array(driver.truth.poses)[:, :2]
    assert np.abs(path - truth_xy).max() < 0.5


def test_live_input_is_recorded_as_truth_too(square_tour: Path) -> None:
    header = upload_source(square_tour, "square").header
    publisher = Publisher("live1", lambda: [])
    driver = ReplayDriver(
        publisher, live_source(header), EngineConfig(particles=1), False, 1, False
    )
    driver.build()
    driver.handle("feed", OdometryMessage(t=0.0, x=0, y=0, theta=0))
    driver.handle("feed", ScanMessage(t=0.0, ranges=[1.0, 1.0, 1.0]))
    driver.handle("feed", TruePoseMessage(t=0.5, x=0.5, y=0.25, theta=0.1))
    assert driver.truth.poses == [(0.5, 0.25, 0.1)] and driver.truth.times == [0.5]
    assert driver.info().message_index == 3 and driver.info().state == "live"


def test_a_driver_publishes_through_its_publisher_only(square_tour: Path) -> None:
    sink = RecordingSink()
    driver = square_driver(square_tour, sink)
    driver.handle("control", StepControl(nodes=2))
    published = driver.publisher.published
    assert published.info == driver.info() and published.snapshot.node_count == 2
    assert sink.updates[-1].session_id == "s1"
    assert [e.node for u in sink.updates for e in u.events if e.type == "node_added"] == [0, 1]


@pytest.mark.parametrize(
    "module, absent",
    [
        ("app.session.driver", ("app.session.session", "app.session.manager")),
        ("app.session.manager", ("fastapi", "starlette", "uvicorn", "viser")),
    ],
)
def test_imports_flow_one_way(module: str, absent: tuple[str, ...]) -> None:
    code = f"import sys, {module}\nprint(','.join(m for m in {absent!r} if m in sys.modules))\n"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == ""
