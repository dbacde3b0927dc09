"""Websocket streaming, both ends: the server's input and event sockets, and the robot side.

Server side: ``EventHub`` fans one session's events out to asyncio subscribers from the
worker thread (``loop.call_soon_threadsafe``; a full subscriber queue drops its oldest
event, so a slow reviewer never stalls the mapping). ``websocket_routes`` adds
``/ws/sessions/{id}/input`` (guide: sensor messages, utterances, control) and
``/ws/sessions/{id}/events`` (guides and reviewers). Robot side: ``stream_tour`` plays a
tour file into a live session's input socket at real time x speed (``websockets``).
"""

from __future__ import annotations

import asyncio
import itertools
import json
import math
import threading
import time
import urllib.request
from pathlib import Path
from typing import Any, TypeVar

from fastapi import FastAPI, WebSocket
from fastapi.concurrency import run_in_threadpool

from app.protocol import ErrorEvent, SessionStateEvent, _Event, parse_input
from app.settings import Role, Settings
from core.errors import SemanticMapsError

E = TypeVar("E", bound=_Event)
CLOSED, GONE = None, object()  # the session was deleted; the client went away
SENSOR_TYPES = ("odometry", "scan", "utterance")
CLOSE_CODES = {401: 4401, 403: 4403, 404: 4404}


class EventHub:
    """Thread-safe fan-out of one session's events to asyncio subscribers."""

    def __init__(self, session_id: str, queue_size: int = 1000) -> None:
        self.session_id = session_id
        self.queue_size = queue_size
        self._seq = itertools.count()
        self._lock = threading.Lock()
        self._subscribers: dict[asyncio.Queue, asyncio.AbstractEventLoop] = {}

    def make(self, cls: type[E], **fields: Any) -> E:
        """An event of this session with the next sequence number."""
        with self._lock:
            seq = next(self._seq)
        return cls(session=self.session_id, seq=seq, **fields)

    def subscribe(self, loop: asyncio.AbstractEventLoop) -> asyncio.Queue:
        queue: asyncio.Queue = asyncio.Queue(self.queue_size)
        with self._lock:
            self._subscribers[queue] = loop
        return queue

    def unsubscribe(self, queue: asyncio.Queue) -> None:
        with self._lock:
            self._subscribers.pop(queue, None)

    def publish(self, event: _Event | None) -> None:
        """Deliver to every subscriber (from any thread); CLOSED: the session is gone."""
        with self._lock:
            targets = list(self._subscribers.items())
        for queue, loop in targets:
            try:
                loop.call_soon_threadsafe(_offer, queue, event)
            except RuntimeError:  # that subscriber's loop is closed
                self.unsubscribe(queue)


def _offer(queue: asyncio.Queue, event: Any) -> None:
    if queue.full():
        queue.get_nowait()
    queue.put_nowait(event)


# --- server side ---

async def _open(websocket: WebSocket, session_id: str, need: Role):
    """Accept, then check the token and the session; on refusal an error event and a close."""
    settings: Settings = websocket.app.state.settings
    await websocket.accept()
    denied = settings.denial(settings.token_from(websocket.headers, websocket.query_params),
                             need)
    session = None
    if denied is None:
        try:
            session = websocket.app.state.manager.get(session_id)
        except SemanticMapsError as error:
            denied = (404, str(error))
    if denied is not None:
        event = ErrorEvent(session=session_id, seq=0, reason=denied[1])
        await websocket.send_text(event.model_dump_json())
        await websocket.close(CLOSE_CODES[denied[0]], denied[1][:120])
    return session


async def _watch_client(websocket: WebSocket, queue: asyncio.Queue) -> None:
    try:
        while (await websocket.receive())["type"] != "websocket.disconnect":
            pass  # the events socket takes no input
    finally:
        _offer(queue, GONE)


async def _take(session, parsed, settings: Settings) -> None:
    if parsed.type in SENSOR_TYPES:
        await run_in_threadpool(session.accept_input, parsed)
        return
    future = await run_in_threadpool(session.control, parsed)
    await asyncio.wait_for(asyncio.wrap_future(future), settings.command_timeout_s)


def websocket_routes(app: FastAPI, settings: Settings) -> None:
    @app.websocket("/ws/sessions/{session_id}/events")
    async def events(websocket: WebSocket, session_id: str) -> None:
        session = await _open(websocket, session_id, "reviewer")
        if session is None:
            return
        queue = session.hub.subscribe(asyncio.get_running_loop())
        watcher = asyncio.create_task(_watch_client(websocket, queue))
        try:
            hello = session.hub.make(SessionStateEvent, status=session.info())
            await websocket.send_text(hello.model_dump_json())
            while (event := await queue.get()) is not GONE:
                if event is CLOSED:
                    await websocket.close(1001, "session deleted")
                    break
                await websocket.send_text(event.model_dump_json())
        finally:
            session.hub.unsubscribe(queue)
            watcher.cancel()

    @app.websocket("/ws/sessions/{session_id}/input")
    async def input_(websocket: WebSocket, session_id: str) -> None:
        session = await _open(websocket, session_id, "guide")
        while session is not None:
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                break
            raw = message.get("text") if message.get("text") is not None else message.get(
                "bytes") or b""
            kind = None
            try:
                parsed = parse_input(raw, settings.max_message_bytes, session.last_input_t)
                kind = parsed.type
                await _take(session, parsed, settings)
            except (SemanticMapsError, asyncio.TimeoutError) as error:
                reason = str(error) or "the session did not answer in time"
                await websocket.send_text(session.error_event(reason, kind).model_dump_json())


# --- robot side ---

def _live_session(base_url: str, header: dict, token: str | None) -> str:
    """Create a live session over REST; returns the input socket's URL."""
    http = base_url.replace("ws://", "http://", 1).replace("wss://", "https://", 1).rstrip("/")
    request = urllib.request.Request(f"{http}/api/sessions", json.dumps(
        {"header": header}).encode(), {"Content-Type": "application/json",
                                       **({"Authorization": f"Bearer {token}"} if token else {})})
    with urllib.request.urlopen(request, timeout=30) as response:
        session_id = json.load(response)["id"]
    return f"{base_url.rstrip('/')}/ws/sessions/{session_id}/input"


async def stream_tour(path: str | Path, url: str, speed: float = 1.0,
                      token: str | None = None) -> tuple[int, list[str], str]:
    """Play a tour's odometry, scans and utterances into a live session at real time x speed.

    ``url``: a session's input socket (``ws://host:port/ws/sessions/ID/input``), or the
    server's base URL (``ws://host:port``) to create a live session from the tour's header.
    Returns (messages sent, the server's error reasons, the socket URL).
    """
    import websockets

    from core.tours.io import TourReader, encode_line

    with TourReader(path) as reader:
        if "/ws/sessions/" not in url:
            url = await asyncio.to_thread(_live_session, url,
                                          reader.header.model_dump(mode="json"), token)
        headers = {"Authorization": f"Bearer {token}"} if token else None
        async with websockets.connect(url, additional_headers=headers, max_size=None) as ws:
            errors: list[str] = []
            listener = asyncio.create_task(_collect_errors(ws, errors))
            sent = await _pace(ws, reader, speed, encode_line)
            await ws.send(json.dumps({"type": "finish"}))
            await asyncio.sleep(0.2)  # let the server report a last error, if any
            listener.cancel()
    return sent, errors, url


async def _pace(ws, reader, speed: float, encode) -> int:
    sent, start, t0 = 0, time.monotonic(), None
    for message in reader:
        if message.type not in SENSOR_TYPES:
            continue  # ground truth stays in the file
        t0 = message.t if t0 is None else t0
        if speed > 0 and math.isfinite(speed):
            await asyncio.sleep(max(start + (message.t - t0) / speed - time.monotonic(), 0))
        await ws.send(encode(message))
        sent += 1
    return sent


async def _collect_errors(ws, errors: list[str]) -> None:
    async for text in ws:
        event = json.loads(text)
        if event.get("type") == "error":
            errors.append(event["reason"])


def main_stream(tour: str, url: str, speed: float = 1.0,
                token: str | None = None) -> tuple[int, str]:
    """``semantic-maps stream TOUR --url ws://...``: exit status and what to print."""
    from websockets.exceptions import WebSocketException

    from core.tours.samples import resolve_tour

    try:
        sent, errors, socket = asyncio.run(stream_tour(resolve_tour(tour), url, speed, token))
    except SemanticMapsError as error:
        return 2, str(error)
    except (OSError, ValueError, WebSocketException) as error:
        return 2, f"cannot stream to {url}: {error}"
    lines = [f"streamed {sent} messages to {socket}"]
    lines += [f"server error: {reason}" for reason in errors[:5]]
    return (1 if errors else 0), "\n".join(lines)
