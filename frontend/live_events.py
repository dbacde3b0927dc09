"""The session's events as they happen, not at the next snapshot: a subscriber of each
session's ``EventHub`` (``app.session.events``, read only) on the viewer's own event loop.

A paused replay publishes no snapshot, so an utterance's outcome (labelled, queued, not
understood, undone) and a seek's reset would reach the browsers only when the map next
changed. ``EventFeed.follow`` subscribes to a session's hub; every batch of events that
arrives is handed to ``on_events(session_id, events)`` on the feed's thread.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable, Sequence
from threading import Thread
from typing import Any

from app.session.events import CLOSED, EventHub

log = logging.getLogger(__name__)
BATCH_MAX = 200  # events handed over at once when they come in a burst


class EventFeed:
    """One asyncio loop in a daemon thread, one task per followed session."""

    def __init__(self, on_events: Callable[[str, Sequence[Any]], None]) -> None:
        self.on_events = on_events
        self.loop = asyncio.new_event_loop()
        self._tasks: dict[str, asyncio.Task] = {}
        self._thread = Thread(target=self.loop.run_forever, name="viewer-events", daemon=True)
        self._thread.start()

    def follow(self, session_id: str, hub: EventHub) -> None:
        """Receive ``session_id``'s events from now on (again: no effect)."""
        asyncio.run_coroutine_threadsafe(self._follow(session_id, hub), self.loop).result(5)

    def following(self) -> set[str]:
        """The sessions followed now."""
        return {sid for sid, task in list(self._tasks.items()) if not task.done()}

    def forget(self, session_id: str) -> None:
        """Stop following ``session_id`` (it was deleted)."""
        task = self._tasks.get(session_id)
        if task is not None:
            self.loop.call_soon_threadsafe(task.cancel)

    def close(self) -> None:
        """Stop every task and the loop."""
        for task in list(self._tasks.values()):
            self.loop.call_soon_threadsafe(task.cancel)
        self.loop.call_soon_threadsafe(self.loop.stop)
        self._thread.join(timeout=2.0)

    async def _follow(self, session_id: str, hub: EventHub) -> None:
        task = self._tasks.get(session_id)
        if task is not None and not task.done():
            return
        queue = hub.subscribe(self.loop)
        self._tasks[session_id] = asyncio.create_task(self._drain(session_id, hub, queue))

    async def _drain(self, session_id: str, hub: EventHub, queue: asyncio.Queue) -> None:
        try:
            while True:
                batch = [await queue.get()]
                while not queue.empty() and len(batch) < BATCH_MAX:
                    batch.append(queue.get_nowait())
                events = [event for event in batch if event is not CLOSED]
                if events:
                    try:
                        self.on_events(session_id, events)
                    except Exception:  # a viewer bug must not end the feed
                        log.exception("viewer: events of %s failed", session_id)
                if len(events) < len(batch):
                    return  # the session was deleted
        finally:
            hub.unsubscribe(queue)
            self._tasks.pop(session_id, None)
