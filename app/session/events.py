"""The event hub: one session's typed events fanned out to asyncio subscribers.

``EventHub.publish`` runs on the session's worker thread and hands each event to every
subscriber's loop (``loop.call_soon_threadsafe``); a full subscriber queue drops its oldest
event, so a slow reviewer never stalls the mapping. An event's ``seq`` is given when it is
published, under the hub's lock: the events a session broadcasts are numbered 0, 1, 2, ...
with no gaps and reach every subscriber in that order, so a gap is a dropped event. Events
made for one socket only (acks, refusals, greetings) are never published here: their
``seq`` stays None (the socket numbers them in ``socket_seq``). ``CLOSED`` tells subscribers the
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
        self._lock = threading.RLock()  # publish may unsubscribe a closed loop
        self._subscribers: dict[asyncio.Queue, asyncio.AbstractEventLoop] = {}

    def make(self, cls: type[E], **fields: Any) -> E:
        """An event of this session, not yet numbered (``publish`` numbers it)."""
        return cls(session=self.session_id, **fields)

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

    def publish(self, event: E | None) -> E | None:
        """Number the event and deliver it to every subscriber (from any thread), in the
        order of the numbers; CLOSED: the session is gone. Returns the numbered event."""
        with self._lock:
            if event is not CLOSED:
                event = event.model_copy(update={"seq": next(self._seq)})
            for queue, loop in list(self._subscribers.items()):
                try:
                    loop.call_soon_threadsafe(_offer, queue, event)
                except RuntimeError:  # that subscriber's loop is closed
                    self.unsubscribe(queue)
        return event


def _offer(queue: asyncio.Queue, event: Any) -> None:
    if queue.full():
        queue.get_nowait()
    queue.put_nowait(event)
