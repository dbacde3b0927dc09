"""The robot side of streaming: ``stream_tour`` plays a tour file into a live session's input
socket at real time x speed (``websockets``), as a robot would.
"""

from __future__ import annotations

import asyncio
import json
import math
import time
import urllib.request
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from core.errors import SemanticMapsError

if TYPE_CHECKING:
    from websockets.asyncio.client import ClientConnection

    from core.tours.format import Message

SENSOR_TYPES = ("odometry", "scan", "utterance")


def _live_session(base_url: str, header: dict, token: str | None) -> str:
    """Create a live session over REST; returns the input socket's URL."""
    http = base_url.replace("ws://", "http://", 1).replace("wss://", "https://", 1).rstrip("/")
    request = urllib.request.Request(
        f"{http}/api/sessions",
        json.dumps({"header": header}).encode(),
        {
            "Content-Type": "application/json",
            **({"Authorization": f"Bearer {token}"} if token else {}),
        },
    )
    with urllib.request.urlopen(request, timeout=30) as response:
        session_id = json.load(response)["id"]
    return f"{base_url.rstrip('/')}/ws/sessions/{session_id}/input"


async def stream_tour(
    path: str | Path, url: str, speed: float = 1.0, token: str | None = None
) -> tuple[int, list[str], str]:
    """Play a tour's odometry, scans and utterances into a live session at real time x speed.

    ``url``: a session's input socket (``ws://host:port/ws/sessions/ID/input``), or the
    server's base URL (``ws://host:port``) to create a live session from the tour's header.
    Returns (messages sent, the server's error reasons, the socket URL).
    """
    import websockets

    from core.tours.io import TourReader, encode_line

    with TourReader(path) as reader:
        if "/ws/sessions/" not in url:
            url = await asyncio.to_thread(
                _live_session, url, reader.header.model_dump(mode="json"), token
            )
        headers = {"Authorization": f"Bearer {token}"} if token else None
        async with websockets.connect(url, additional_headers=headers, max_size=None) as ws:
            errors: list[str] = []
            listener = asyncio.create_task(_collect_errors(ws, errors))
            sent = await _pace(ws, reader, speed, encode_line)
            await ws.send(json.dumps({"type": "finish"}))
            await asyncio.sleep(0.2)  # let the server report a last error, if any
            listener.cancel()
    return sent, errors, url


async def _pace(
    ws: ClientConnection,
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
        await ws.send(encode(message))
        sent += 1
    return sent


async def _collect_errors(ws: ClientConnection, errors: list[str]) -> None:
    """Append the reason of every ``error`` event the server sends until cancelled."""
    async for text in ws:
        event = json.loads(text)
        if event.get("type") == "error":
            errors.append(event["reason"])


def main_stream(
    tour: str, url: str, speed: float = 1.0, token: str | None = None
) -> tuple[int, str]:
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
