"""The server side of a live bridge: a live session's input socket that survives drops.

``SessionLink`` creates a live session from a header (``POST /api/sessions``) or joins one
by id, sends tour messages over ``/ws/sessions/{id}/input`` and collects the reasons of
the ``error`` events the server sends back. The session protocol journals every message it
takes before the next one is read and has no acknowledgements, so after a dropped socket
the link reconnects, waits until the session's clock (``t`` of ``GET /api/sessions/{id}``,
the last message it fed) reaches the last time sent, or stands still for ``STALL_S``, and
resends the messages it still holds that are later than that clock: what the session took
is not sent twice, and what was lost in the drop is sent again. Messages at exactly the
session's last time are taken as delivered.
"""

from __future__ import annotations

import asyncio
import json
import logging
import time
import urllib.error
import urllib.request
from collections import deque
from typing import TYPE_CHECKING

from core.errors import SemanticMapsError

if TYPE_CHECKING:
    from websockets.asyncio.client import ClientConnection

    from core.tours.format import Message, TourHeader

log = logging.getLogger(__name__)

RESEND_WINDOW = 20_000  # messages kept for a resend: minutes of scans and odometry
SETTLE_POLL_S = 0.2
STALL_S = 5.0  # a clock this long unchanged has taken everything that reached the server


class SessionLinkError(SemanticMapsError):
    """The server refused the session, or cannot be reached."""


def http_base(url: str) -> str:
    """``ws://host:port/...`` or ``http://host:port`` -> ``http://host:port``."""
    url = url.replace("ws://", "http://", 1).replace("wss://", "https://", 1)
    return url.split("/ws/", 1)[0].split("/api/", 1)[0].rstrip("/")


class SessionLink:
    """A live session's input socket, reconnected and resumed when it drops."""

    def __init__(
        self, server_url: str, token: str | None = None, retry_s: float = 1.0, tries: int = 30
    ) -> None:
        self.base = http_base(server_url)
        self.token, self.retry_s, self.tries = token, retry_s, tries
        self.session_id: str | None = None
        self.errors: list[str] = []
        self.sent = 0
        self.reconnects = 0
        self._kept: deque[tuple[float, str]] = deque(maxlen=RESEND_WINDOW)
        self._ws: ClientConnection | None = None
        self._listener: asyncio.Task | None = None
        self._last_sent_t: float | None = None

    def _request(self, method: str, path: str, body: dict | None = None) -> dict:
        headers = {"Content-Type": "application/json"}
        if self.token:
            headers["Authorization"] = f"Bearer {self.token}"
        data = json.dumps(body).encode() if body is not None else None
        request = urllib.request.Request(self.base + path, data, headers, method=method)
        try:
            with urllib.request.urlopen(request, timeout=30) as response:
                return json.load(response)
        except urllib.error.HTTPError as error:
            detail = error.read().decode(errors="replace")[:300]
            raise SessionLinkError(f"{method} {path}: HTTP {error.code} {detail}") from error

    async def create(self, header: TourHeader, particles: int | None, seed: int | None) -> str:
        """A new live session mapping input with this header; its id."""
        body: dict = {"header": header.model_dump(mode="json")}
        body |= {k: v for k, v in {"particles": particles, "seed": seed}.items() if v is not None}
        info = await asyncio.to_thread(self._request, "POST", "/api/sessions", body)
        self.session_id = str(info["id"])
        return self.session_id

    def info(self) -> dict:
        """The session's ``GET /api/sessions/{id}``."""
        return self._request("GET", f"/api/sessions/{self.session_id}")

    async def connect(self, session_id: str | None = None) -> None:
        """Open the input socket of the session (joined by id, or the one created)."""
        import websockets

        self.session_id = session_id or self.session_id
        if self.session_id is None:
            raise SessionLinkError("no session to connect to: create one or give its id")
        await asyncio.to_thread(self.info)  # a session that does not exist fails here
        ws_base = self.base.replace("http://", "ws://", 1).replace("https://", "wss://", 1)
        url = f"{ws_base}/ws/sessions/{self.session_id}/input"
        headers = {"Authorization": f"Bearer {self.token}"} if self.token else None
        self._ws = await websockets.connect(url, additional_headers=headers, max_size=None)
        self._listener = asyncio.create_task(self._collect_errors(self._ws))

    async def _collect_errors(self, ws: ClientConnection) -> None:
        from websockets.exceptions import ConnectionClosed

        try:
            async for text in ws:
                event = json.loads(text)
                if event.get("type") == "error":
                    self.errors.append(str(event.get("reason")))
                    log.warning("session %s refused input: %s", self.session_id, event["reason"])
        except ConnectionClosed:
            pass

    async def send(self, message: Message) -> None:
        """Send one message; after a drop, reconnect, resume, then send it."""
        from websockets.exceptions import ConnectionClosed

        from core.tours.io import encode_line

        text = encode_line(message)
        self._kept.append((message.t, text))
        try:
            assert self._ws is not None, "connect first"
            await self._ws.send(text)
            self.sent += 1
            self._last_sent_t = message.t
        except (ConnectionClosed, OSError):
            await self._resume()

    async def _settled_clock(self) -> float | None:
        """The session's clock once it has taken all we sent, or once it stops moving for
        ``STALL_S`` (what was lost in the drop never arrives)."""
        last, changed = None, time.monotonic()
        while True:
            t = (await asyncio.to_thread(self.info)).get("t")
            if t is not None and self._last_sent_t is not None and t >= self._last_sent_t:
                return t
            if t != last:
                last, changed = t, time.monotonic()
            elif time.monotonic() - changed > STALL_S:
                return t
            await asyncio.sleep(SETTLE_POLL_S)

    async def _resume(self) -> None:
        for attempt in range(self.tries):
            await asyncio.sleep(self.retry_s if attempt else 0.0)
            try:
                await self.close()
                await self.connect()
                clock = await self._settled_clock()
                assert self._ws is not None
                for t, text in list(self._kept):
                    if clock is None or t > clock:
                        await self._ws.send(text)
                        self.sent += 1
                        self._last_sent_t = t
                self.reconnects += 1
                log.info("session %s: resumed after its clock %s", self.session_id, clock)
                return
            except (OSError, urllib.error.URLError, SessionLinkError) as error:
                log.warning("session %s: reconnecting (%s)", self.session_id, error)
            except Exception as error:  # websockets' own errors: retry as well
                if "websockets" not in type(error).__module__:
                    raise
                log.warning("session %s: reconnecting (%s)", self.session_id, error)
        raise SessionLinkError(f"session {self.session_id}: the server did not come back")

    async def finish(self) -> None:
        """Tell the session the tour is over (it closes the node still open)."""
        if self._ws is not None:
            await self._ws.send(json.dumps({"type": "finish"}))
            await asyncio.sleep(0.2)  # let the server report a last error, if any

    async def close(self) -> None:
        """Close the socket (the session stays; a later link can resume it)."""
        if self._listener is not None:
            self._listener.cancel()
            self._listener = None
        if self._ws is not None:
            await self._ws.close()
            self._ws = None
