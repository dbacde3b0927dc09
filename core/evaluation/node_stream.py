"""A replay's nodes, built in a second process while this one runs the particles.

Reading a tour and building its nodes (the front end's scan matching, the local maps) depend
on the tour alone, never on the particles. So a replay of a file can build them in a worker
process while this process runs Algorithm 1 on the nodes already built: on two cores a
replay then takes about the longer of the two parts instead of their sum (the pipeline of
Cartographer's local and global SLAM, here across processes because both parts hold
Python's GIL). The worker is forked, so it starts with this process's modules and compiled
kernels loaded; it runs the same ``node_builder`` an engine runs in-process, measures each
node's temporal edge as the engine would (it depends on the two nodes alone) and sends the
node as it finishes, so the engine gets the same values and gives the same results.

Each node comes with the worker's time on the scan that finished it, which counts in that
node's latency as it does in ``Engine.feed``, and with the fraction of the file read by then.
Where forking is unsafe or impossible (not Linux: macOS's system libraries are not
fork-safe; no ``fork`` start method; a daemonic process, such as a process pool's
worker, which may not have children; other Python threads running, which a fork would copy
mid-step) ``tour_nodes`` builds in this process: the same nodes, on one core.
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import queue
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path

from core.config import EngineConfig
from core.errors import SemanticMapsError
from core.evaluation.ground_truth import TruthRecorder
from core.mapping.nodes import Node, node_builder
from core.mapping.pose_graph import Constraint
from core.mapping.scan_matching import ScanMatcher
from core.mapping.temporal import temporal_measurement
from core.threads import one_thread_each
from core.tours.io import TourReader

_POLL_S = 0.5  # how often a waiting replay checks that its worker is still alive


@dataclass(frozen=True)
class BuiltNode:
    """A finished node; ``front_end_s``: the time spent on the scan that finished it (no
    scan for the tour's last node: the end of the file did) and on ``temporal``, the node's
    edge to the previous one when the worker measured it (None: the engine measures it)."""

    node: Node
    front_end_s: float
    fraction_read: float
    temporal: Constraint | None = None


class NodeWorkerError(SemanticMapsError):
    """The worker process building a replay's nodes died without saying why."""


def can_fork() -> bool:
    """Whether a worker process may be forked from here (see the module docstring)."""
    return (
        sys.platform.startswith("linux")  # macOS's system libraries are not fork-safe
        and "fork" in multiprocessing.get_all_start_methods()
        and not multiprocessing.current_process().daemon
        and threading.active_count() == 1
    )


def tour_nodes(
    path: str | Path, config: EngineConfig, recorder: TruthRecorder, fork: bool
) -> Iterator[BuiltNode]:
    """The nodes of the tour file at ``path`` in order, built in a forked worker when
    ``fork`` (and ``can_fork()``), else here; the tour's ground truth goes into ``recorder``
    (complete once the iterator is exhausted)."""
    if fork and can_fork():
        return _forked(path, config, recorder)
    return _built(path, config, recorder)


def _built(path: str | Path, config: EngineConfig, recorder: TruthRecorder) -> Iterator[BuiltNode]:
    with TourReader(path) as reader:
        builder = node_builder(reader.header, config)
        for message in reader:
            recorder.feed(message)
            started = time.perf_counter()
            finished = list(builder.feed(message))  # the scan's whole work, as Engine.feed
            front_end_s = time.perf_counter() - started
            for node in finished:
                yield BuiltNode(node, front_end_s, reader.fraction_read())
        last = builder.finish()
        if last is not None:
            yield BuiltNode(last, 0.0, 1.0)


def _forked(path: str | Path, config: EngineConfig, recorder: TruthRecorder) -> Iterator[BuiltNode]:
    context = multiprocessing.get_context("fork")
    results: multiprocessing.Queue = context.Queue()
    # One thread each from before the fork, for both processes: the worker inherits it. A
    # forked child must not resize OpenCV's pool itself: the pool's threads stayed behind
    # in this process, and cv2.setNumThreads waits for them for ever (it hung in the test
    # suite once an earlier test had run OpenCV on several threads).
    with one_thread_each():
        worker = context.Process(target=_work, args=(path, config, results), daemon=True)
        worker.start()
        try:
            yield from _received(results, worker, recorder)
        finally:
            if worker.is_alive():  # the replay stopped early (an error, or a consumer that quit)
                worker.terminate()
            worker.join()
            results.close()


def _received(
    results: multiprocessing.Queue,
    worker: multiprocessing.process.BaseProcess,
    recorder: TruthRecorder,
) -> Iterator[BuiltNode]:
    while True:
        kind, value = _next(results, worker)
        if kind == "node":
            yield value
        elif kind == "truth":
            recorder.merge(value)
            return
        else:
            raise value


def _next(results: multiprocessing.Queue, worker: multiprocessing.process.BaseProcess) -> tuple:
    while True:
        try:
            return results.get(timeout=_POLL_S)
        except queue.Empty:
            if not worker.is_alive() and results.empty():
                raise NodeWorkerError(
                    f"the process building the tour's nodes ended (exit code {worker.exitcode})"
                ) from None


def _work(path: str | Path, config: EngineConfig, results: multiprocessing.Queue) -> None:
    """The worker: every node, then ("truth", recorder); or ("error", what went wrong).
    It stops at the next node once the replay's process is gone (killed, say), instead of
    reading the rest of the tour for nobody."""
    recorder, replaying = TruthRecorder(), os.getppid()
    try:  # on one BLAS and one OpenCV thread, set before the fork (``_forked``)
        for built in _with_temporal(_built(path, config, recorder), config):
            if os.getppid() != replaying:
                return
            results.put(("node", built))
        results.put(("truth", recorder))
    except BaseException as error:  # noqa: BLE001 - every failure goes back to the replay
        results.put(("error", _sendable(error)))
    results.close()
    results.join_thread()  # everything queued is written before the process exits


def _with_temporal(nodes: Iterator[BuiltNode], config: EngineConfig) -> Iterator[BuiltNode]:
    """Each node with its temporal edge, measured as the engine would (its own matcher:
    the matcher's memo holds derived grids, never results)."""
    matcher = ScanMatcher(config.matcher)
    previous: Node | None = None
    for built in nodes:
        started = time.perf_counter()
        temporal = (
            None
            if previous is None
            else temporal_measurement(
                previous, built.node, matcher, config.matcher, config.odometry
            )
        )
        previous = built.node
        spent_s = built.front_end_s + time.perf_counter() - started
        yield replace(built, front_end_s=spent_s, temporal=temporal)


def _sendable(error: BaseException) -> BaseException:
    """``error`` if it survives pickling (project errors do), else a plain one naming it."""
    try:
        pickle.loads(pickle.dumps(error))
        return error
    except Exception:  # noqa: BLE001 - whatever the reason, send what can be sent
        return NodeWorkerError(f"{type(error).__name__}: {error}")
