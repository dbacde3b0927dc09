"""A replay's nodes built in a forked worker: the same nodes, truth and result as in-process,
a malformed line's error as it is in-process, and no worker left behind."""

from __future__ import annotations

import json
import multiprocessing
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from threadpoolctl import threadpool_info

from core.config import EngineConfig
from core.errors import TourFormatError
from core.evaluation import node_stream
from core.evaluation.ground_truth import TruthRecorder
from core.evaluation.node_stream import NodeWorkerError, can_fork, tour_nodes
from core.evaluation.replay import replay
from core.mapping.scan_matching import ScanMatcher
from core.mapping.temporal import temporal_measurement

FRESH = "SEMANTIC_MAPS_NODE_STREAM_TEST_CHILD"  # set in the fresh interpreter a test reruns in


@pytest.fixture(autouse=True)
def may_fork(request: pytest.FixtureRequest) -> None:
    """Forking needs this process without other threads. Where an earlier test left one
    running (schemathesis' event-loop thread outlives its test module), the test runs in a
    fresh interpreter instead, and must pass there."""
    if request.node.name.startswith("test_with_other_threads") or can_fork():
        return
    if os.environ.get(FRESH):  # already the fresh interpreter: nothing more to try
        pytest.skip(f"this process may not fork: threads {threading.enumerate()}")
    command = [sys.executable, "-m", "pytest", f"{__file__}::{request.node.name}", "-q"]
    command += ["-p", "no:cacheprovider"]
    fresh = subprocess.run(
        command, capture_output=True, text=True, timeout=600, env={**os.environ, FRESH: "1"}
    )
    assert fresh.returncode == 0, fresh.stdout[-3000:] + fresh.stderr[-2000:]
    pytest.skip("passed in a fresh interpreter (this one runs other threads)")


def _nodes(path: Path, fork: bool) -> tuple[list, TruthRecorder]:
    recorder = TruthRecorder()
    built = list(tour_nodes(path, EngineConfig(particles=3), recorder, fork))
    return built, recorder


def test_forked_nodes_and_truth_equal_the_in_process_ones(stata_floor1_start: Path) -> None:
    (forked, forked_truth), (here, here_truth) = (
        _nodes(stata_floor1_start, True),
        _nodes(stata_floor1_start, False),
    )
    assert len(forked) == len(here) > 20
    for a, b in zip(forked, here):
        assert (a.node.id, a.node.t, a.node.utterances, a.node.scan_t) == (
            b.node.id,
            b.node.t,
            b.node.utterances,
            b.node.scan_t,
        )
        assert np.array_equal(a.node.T_odom_node, b.node.T_odom_node)
        assert np.array_equal(a.node.local_map.points_node, b.node.local_map.points_node)
        assert not a.node.local_map.points_node.flags.writeable  # values stay immutable
        assert np.array_equal(a.node.T_node_scans, b.node.T_node_scans)
        assert a.fraction_read == b.fraction_read and a.front_end_s >= 0.0
    assert forked[-1].fraction_read == 1.0
    assert any(b.node.utterances for b in forked)
    assert forked_truth.poses == here_truth.poses and len(forked_truth.poses) > 100
    assert forked_truth.times == here_truth.times


def test_the_worker_measures_temporal_edges_as_the_engine_does(stata_floor1_start: Path) -> None:
    config = EngineConfig(particles=3)
    (forked, _), (here, _) = _nodes(stata_floor1_start, True), _nodes(stata_floor1_start, False)
    assert forked[0].temporal is None and all(b.temporal is None for b in here)
    matcher = ScanMatcher(config.matcher)
    for previous, built in zip(here, forked[1:]):
        expected = temporal_measurement(
            previous.node, built.node, matcher, config.matcher, config.odometry
        )
        assert built.temporal is not None
        assert (built.temporal.i, built.temporal.j) == (previous.node.id, built.node.id)
        assert np.array_equal(built.temporal.T_i_j, expected.T_i_j)
        assert np.array_equal(built.temporal.covariance, expected.covariance)


def test_a_forked_replay_gives_the_in_process_result(stata_floor1_start: Path) -> None:
    config = EngineConfig(particles=5)
    forked, here = (
        replay(stata_floor1_start, config, fork=True),
        replay(stata_floor1_start, config, fork=False),
    )
    assert json.dumps(forked.snapshot.to_dict()) == json.dumps(here.snapshot.to_dict())
    assert json.dumps(forked.metrics) == json.dumps(here.metrics)
    assert len(forked.engine.timings) == len(here.engine.timings) > 20
    assert not multiprocessing.active_children()  # the worker was joined


def test_a_malformed_line_raises_in_the_replay_as_it_does_in_process(
    stata_floor1_start: Path, tmp_path: Path
) -> None:
    lines = stata_floor1_start.read_text().splitlines()
    lines[1200] = lines[1200].replace('"t":', '"t": "soon", "x":', 1)
    broken = tmp_path / "broken.jsonl"
    broken.write_text("\n".join(lines) + "\n")
    errors = []
    for fork in (True, False):
        with pytest.raises(TourFormatError) as raised:
            replay(broken, EngineConfig(particles=2), fork=fork)
        errors.append((str(raised.value), raised.value.location))
    assert errors[0] == errors[1] and errors[0][1] == 1201
    assert not multiprocessing.active_children()


def test_a_worker_that_dies_is_an_error_not_a_hang(
    stata_floor1_start: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def dies(*_: object) -> None:
        os._exit(3)  # the forked worker runs this module as patched here

    monkeypatch.setattr(node_stream, "_built", dies)
    with pytest.raises(NodeWorkerError, match="exit code 3"):
        list(tour_nodes(stata_floor1_start, EngineConfig(particles=2), TruthRecorder(), fork=True))


ORPHAN = """
import multiprocessing, sys, time
from core.config import EngineConfig
from core.evaluation.ground_truth import TruthRecorder
from core.evaluation.node_stream import tour_nodes
from core.tours.samples import resolve_tour
nodes = tour_nodes(resolve_tour("intel"), EngineConfig(), TruthRecorder(), fork=True)
next(nodes)
print(multiprocessing.active_children()[0].pid, flush=True)
time.sleep(600)
"""


def test_a_worker_whose_replay_is_killed_stops_soon() -> None:
    """intel's front end takes seconds more after its first node; killed, the replay's
    process cannot stop its worker, which must notice by itself."""
    replay_process = subprocess.Popen(
        [sys.executable, "-c", ORPHAN], stdout=subprocess.PIPE, text=True
    )
    assert replay_process.stdout is not None
    worker = int(replay_process.stdout.readline())
    replay_process.kill()
    replay_process.wait()
    deadline = time.monotonic() + 3.0
    while _running(worker) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _running(worker)


def _running(pid: int) -> bool:
    """Whether ``pid`` is a live process (a zombie, exited but not yet reaped, is not)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_a_consumer_that_stops_early_leaves_no_worker(stata_floor1_start: Path) -> None:
    nodes = tour_nodes(stata_floor1_start, EngineConfig(particles=2), TruthRecorder(), fork=True)
    assert next(nodes).node.id == 0
    assert multiprocessing.active_children()
    nodes.close()
    assert not multiprocessing.active_children()


def test_while_nodes_stream_in_opencv_keeps_one_thread_and_blas_one_always(
    stata_floor1_start: Path,
) -> None:
    def blas_threads() -> set[int]:
        return {pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"}

    opencv_before = cv2.getNumThreads()
    nodes = tour_nodes(stata_floor1_start, EngineConfig(particles=2), TruthRecorder(), fork=True)
    next(nodes)
    assert blas_threads() == {1} and cv2.getNumThreads() == 1  # the worker has the other core
    list(nodes)
    assert blas_threads() == {1} and cv2.getNumThreads() == opencv_before


AFTER_OPENCV_THREADS = """
import sys
import cv2
import numpy as np
from core.config import EngineConfig
from core.evaluation.ground_truth import TruthRecorder
from core.evaluation.node_stream import tour_nodes
cv2.setNumThreads(2)
image = np.random.default_rng(0).random((1500, 1500), dtype=np.float32)
for _ in range(3):  # OpenCV's pool now has its threads
    cv2.GaussianBlur(image, (31, 31), 5)
nodes = list(tour_nodes(sys.argv[1], EngineConfig(particles=2), TruthRecorder(), fork=True))
print(len(nodes), cv2.getNumThreads())
"""


def test_a_replay_forks_after_opencv_ran_on_several_threads(stata_floor1_start: Path) -> None:
    """A forked child that resized OpenCV's pool, whose threads stayed in the parent, waited
    for them for ever: the node worker hung in the suite once an earlier test had run
    OpenCV on two threads. The worker must start, finish and leave the pool as it was."""
    done = subprocess.run(
        [sys.executable, "-c", AFTER_OPENCV_THREADS, str(stata_floor1_start)],
        capture_output=True,
        text=True,
        timeout=120,  # about 5 s when it works
    )
    assert done.returncode == 0, done.stderr[-2000:]
    count, threads = done.stdout.split()
    assert int(count) > 20 and int(threads) == 2


def test_with_other_threads_running_the_nodes_are_built_here(stata_floor1_start: Path) -> None:
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        assert not can_fork()
        nodes = tour_nodes(
            stata_floor1_start, EngineConfig(particles=2), TruthRecorder(), fork=True
        )
        assert next(nodes).node.id == 0
        assert not multiprocessing.active_children()
        nodes.close()
    finally:
        stop.set()
        other.join()
