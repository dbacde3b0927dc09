"""The robot side of streaming: ``stream_tour`` plays a tour file into a live session's input
socket at real time x speed (``websockets``), as a robot would.

URLs may be given as ``http(s)://`` or ``ws(s)://``: REST goes over http, the socket over
ws. A session the streamer created and then could not stream to is deleted again.

``Delivery`` numbers every message (``seq``), keeps it until the server acks it, and after a
dropped connection opens the socket again and re-sends everything not yet acked; the server
acks a number it has seen without applying it twice (``docs/protocol.md``, delivery).
Refusals are final and collected.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import math
import time
import urllib.request
from collections.abc import Callable, Iterable
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, NamedTuple

from core.errors import SemanticMapsError

if TYPE_CHECKING:
    from websockets.asyncio.client import ClientConnection

    from core.tours.format import Message

SENSOR_TYPES = ("odometry", "scan", "utterance")


class Streamed(NamedTuple):
    """What ``stream_tour`` did: messages sent, the server's refusals, the socket's URL and
    how often the connection dropped and was resumed."""

    sent: int
    errors: list[str]
    url: str
    reconnects: int


class Delivery:
    """Numbered, acked input to one input socket, reconnecting up to ``retries`` times."""

    def __init__(
        self,
        url: str,
        headers: dict[str, str] | None = None,
        retries: int = 5,
        backoff_s: float = 0.5,
    ) -> None:
        self.url, self.headers, self.retries, self.backoff_s = url, headers, retries, backoff_s
        self.errors: list[str] = []
        self.reconnects = 0
        self._next = 0
        self._unacked: dict[int, str] = {}
        self._ws: ClientConnection | None = None
        self._listener: asyncio.Task | None = None

    async def __aenter__(self) -> Delivery:
        await self._connect()
        return self

    async def __aexit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        await self._disconnect()

    async def send(self, message_json: str) -> None:
        """Send one input message (a JSON object's text) with the next sequence number."""
        seq, self._next = self._next, self._next + 1
        numbered = f'{message_json.rstrip()[:-1]},"seq":{seq}}}'
        self._unacked[seq] = numbered
        await self._send(numbered)

    async def drain(self, timeout_s: float = 30.0) -> bool:
        """Wait until the server acked (or refused) everything sent; False on timeout."""
        for _ in range(max(int(timeout_s / 0.05), 1)):
            if not self._unacked:
                return True
            if self._listener is not None and self._listener.done():
                await self._reconnect()
            await asyncio.sleep(0.05)
        return not self._unacked

    async def _send(self, text: str) -> None:
        from websockets.exceptions import ConnectionClosed

        try:
            assert self._ws is not None
            await self._ws.send(text)
        except ConnectionClosed:
            await self._reconnect()  # which re-sends ``text`` with the rest not yet acked

    async def _connect(self) -> None:
        import websockets

        self._ws = await websockets.connect(
            self.url, additional_headers=self.headers, max_size=None
        )
        self._listener = asyncio.create_task(self._listen(self._ws))

    async def _reconnect(self) -> None:
        from websockets.exceptions import ConnectionClosed

        for attempt in range(self.retries):
            await self._disconnect()
            await asyncio.sleep(self.backoff_s * 2**attempt)
            try:
                await self._connect()
                assert self._ws is not None
                for text in list(self._unacked.values()):
                    await self._ws.send(text)
            except (OSError, ConnectionClosed):
                continue
            self.reconnects += 1
            return
        raise ConnectionError(f"{self.url}: the connection dropped {self.retries} times")

    async def _disconnect(self) -> None:
        if self._listener is not None:
            self._listener.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await self._listener
        if self._ws is not None:
            with contextlib.suppress(Exception):
                await self._ws.close()

    async def _listen(self, ws: ClientConnection) -> None:
        """Clear acked numbers; note refusals (final: not re-sent)."""
        from websockets.exceptions import ConnectionClosed

        with contextlib.suppress(ConnectionClosed):
            async for text in ws:
                event = json.loads(text)
                if event.get("type") in ("ack", "error"):
                    self._unacked.pop(event.get("input_seq"), None)
                if event.get("type") == "error":
                    self.errors.append(event["reason"])


def _scheme(url: str, secure: str, plain: str) -> str:
    """``url`` with its scheme turned to ``plain`` (http/ws) or ``secure`` (https/wss)."""
    for prefix in ("https://", "wss://"):
        if url.startswith(prefix):
            return secure + "://" + url[len(prefix) :]
    for prefix in ("http://", "ws://"):
        if url.startswith(prefix):
            return plain + "://" + url[len(prefix) :]
    raise SemanticMapsError(f"{url!r}: the URL must start with http://, https://, ws:// or wss://")


def _rest(base_url: str, method: str, path: str, body: dict | None, token: str | None) -> bytes:
    request = urllib.request.Request(
        f"{_scheme(base_url, 'https', 'http').rstrip('/')}{path}",
        json.dumps(body).encode() if body is not None else None,
        {
            "Content-Type": "application/json",
            **({"Authorization": f"Bearer {token}"} if token else {}),
        },
        method=method,
    )
    with urllib.request.urlopen(request, timeout=30) as response:
        return response.read()


def _live_session(base_url: str, header: dict, token: str | None) -> str:
    """Create a live session over REST; returns its id."""
    return json.loads(_rest(base_url, "POST", "/api/sessions", {"header": header}, token))["id"]


async def stream_tour(
    path: str | Path, url: str, speed: float = 1.0, token: str | None = None
) -> Streamed:
    """Play a tour's odometry, scans and utterances into a live session at real time x speed.

    ``url``: a session's input socket (``ws://host:port/ws/sessions/ID/input``), or the
    server's base URL (``ws://host:port``) to create a live session from the tour's header.
    Every message is numbered and kept until acked; a dropped connection is resumed.
    """
    from websockets.exceptions import WebSocketException

    from core.tours.io import TourReader, encode_line

    url = _scheme(url, "wss", "ws")
    created = None
    with TourReader(path) as reader:
        if "/ws/sessions/" not in url:
            header = reader.header.model_dump(mode="json")
            created = await asyncio.to_thread(_live_session, url, header, token)
            url = f"{url.rstrip('/')}/ws/sessions/{created}/input"
        headers = {"Authorization": f"Bearer {token}"} if token else None
        try:
            async with Delivery(url, headers) as delivery:
                sent = await _pace(delivery, reader, speed, encode_line)
                await delivery.send(json.dumps({"type": "finish"}))
                if not await delivery.drain():
                    delivery.errors.append("some messages were never acknowledged")
        except (OSError, WebSocketException):
            if created is not None:  # do not leave an empty session behind
                gone = f"/api/sessions/{created}"
                base = url.split("/ws/sessions/")[0]
                await asyncio.to_thread(_rest, base, "DELETE", gone, None, token)
            raise
    return Streamed(sent, delivery.errors, url, delivery.reconnects)


async def _pace(
    delivery: Delivery,
    reader: Iterable[Message],
    speed: float,
    encode: Callable[[Message], str],
) -> int:
    """Send the sensor messages at tour time / speed (speed 0 or inf: at once); the count."""
    sent, start = 0, time.monotonic()
    t0: float | None = None
    for message in reader:
        if message.type not in SENSOR_TYPES:
            continue  # ground truth stays in the file
        t0 = message.t if t0 is None else t0
        if speed > 0 and math.isfinite(speed):
            await asyncio.sleep(max(start + (message.t - t0) / speed - time.monotonic(), 0))
        await delivery.send(encode(message))
        sent += 1
    return sent


def main_stream(
    tour: str, url: str, speed: float = 1.0, token: str | None = None
) -> tuple[int, str]:
    """``semantic-maps stream TOUR --url ws://...``: exit status and what to print."""
    from websockets.exceptions import WebSocketException

    from core.tours.samples import resolve_tour

    try:
        streamed = asyncio.run(stream_tour(resolve_tour(tour), url, speed, token))
    except SemanticMapsError as error:
        return 2, str(error)
    except (OSError, ValueError, WebSocketException) as error:
        return 2, f"cannot stream to {url}: {error}"
    lines = [f"streamed {streamed.sent} messages to {streamed.url}"]
    if streamed.reconnects:
        lines.append(f"resumed after {streamed.reconnects} dropped connection(s)")
    lines += [f"server error: {reason}" for reason in streamed.errors[:5]]
    return (1 if streamed.errors else 0), "\n".join(lines)
