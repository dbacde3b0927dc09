"""Snapshots of a short stata_floor1 prefix, a viser server on a free port, typed events."""

from __future__ import annotations

import itertools
import socket

import pytest

from app.session.protocol import SessionInfo, SessionStateEvent, UtteranceEvent
from core.config import EngineConfig
from core.evaluation.replay import ReplayResult, replay
from core.tours.io import TourReader, write_tour
from core.tours.samples import resolve_tour


def _prefix(tmp_path_factory, messages: int) -> ReplayResult:
    source = resolve_tour("stata_floor1")
    path = tmp_path_factory.mktemp("tours") / f"stata_floor1_{messages}.jsonl.gz"
    with TourReader(source) as reader:
        write_tour(path, reader.header, itertools.islice(reader, messages))
    return replay(path, EngineConfig(particles=3))


@pytest.fixture(scope="session")
def early(tmp_path_factory) -> ReplayResult:
    """The first 1000 messages: ~15 nodes, one label heard."""
    return _prefix(tmp_path_factory, 1000)


@pytest.fixture(scope="session")
def later(tmp_path_factory) -> ReplayResult:
    """The first 1500 messages: ~23 nodes, three labels heard."""
    return _prefix(tmp_path_factory, 1500)


def local_maps(result: ReplayResult) -> list:
    return [node.local_map for node in result.engine.nodes]


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.fixture()
def server():
    import viser

    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    yield server
    server.stop()


TEXT = "The lab is down the hall"


def said(
    seq: int, status: str, node: int | None, text: str = TEXT, detail: str = ""
) -> UtteranceEvent:
    """An utterance event of session "tour", as the session worker sends it."""
    return UtteranceEvent(
        session="tour", seq=seq, node=node, t=1.0, text=text, status=status, detail=detail
    )


def state(seq: int, reset: bool) -> SessionStateEvent:
    """A session_state event of session "tour" (``reset``: a seek re-ran the tour)."""
    info = SessionInfo(
        id="tour",
        kind="sample",
        tour="stata_floor1",
        state="playing",
        speed=1.0,
        particles=3,
        nodes=12,
        baseline_nodes=None,
        t=1.0,
        message_index=40,
        messages_total=100,
        t_span=(0.0, 10.0),
    )
    return SessionStateEvent(session="tour", seq=seq, status=info, reset=reset)
