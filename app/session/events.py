"""The event hub: one session's typed events fanned out to asyncio subscribers.

``EventHub.publish`` runs on the session's worker thread and hands each event to every
subscriber's loop (``loop.call_soon_threadsafe``); a full subscriber queue drops its oldest
event, so a slow reviewer never stalls the mapping. ``CLOSED`` tells subscribers the
session was deleted; ``GONE`` marks a subscriber whose client went away.
"""

from __future__ import annotations

import asyncio
import itertools
import threading
from typing import Any, TypeVar

from app.session.protocol import _Event

E = TypeVar("E", bound=_Event)
CLOSED, GONE = None, object()  # the session was deleted; the client went away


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
        """A queue on ``loop`` that gets every event published from now on."""
        queue: asyncio.Queue = asyncio.Queue(self.queue_size)
        with self._lock:
            self._subscribers[queue] = loop
        return queue

    def unsubscribe(self, queue: asyncio.Queue) -> None:
        """Stop delivering to ``queue`` (its client went away)."""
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
