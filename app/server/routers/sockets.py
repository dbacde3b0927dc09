"""The two websockets: ``/ws/sessions/{id}/input`` (guide: sensor messages, utterances,
control; a message refused, by the socket or later by the session's worker, gets an
``error`` event back on this socket and the socket stays open; a message with a ``seq``
gets an ``ack`` once applied, and a ``seq`` seen before is acked, not applied again) and
``/ws/sessions/{id}/events`` (guides and reviewers: the session's typed events).

A refused socket is accepted, sent one ``error`` event and closed with 4401, 4403 or 4404.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
from collections.abc import Callable
from concurrent.futures import Future
from functools import partial

from fastapi import APIRouter, WebSocket, WebSocketDisconnect
from fastapi.concurrency import run_in_threadpool

from app.server import worker
from app.server.auth import foreign_origin, manager_of, settings_of
from app.session.decoding import parse_numbered
from app.session.events import CLOSED, GONE, _offer
from app.session.protocol import (
    AckEvent,
    Control,
    ErrorEvent,
    Input,
    SessionStateEvent,
    UtteranceInput,
)
from app.session.session import DUPLICATE, Session
from app.settings import Role, Settings, chosen_subprotocol
from core.errors import SemanticMapsError
from core.tours.format import OdometryMessage, ScanMessage, UtteranceMessage

SENSOR_MESSAGES = (OdometryMessage, ScanMessage, UtteranceMessage, UtteranceInput)
CLOSE_CODES = {401: 4401, 403: 4403, 404: 4404}

router = APIRouter(prefix="/ws/sessions/{session_id}")


async def _open(websocket: WebSocket, session_id: str, need: Role) -> Session | None:
    """Accept, then check the token and the session; on refusal an error event and a close."""
    settings = settings_of(websocket)
    await websocket.accept(subprotocol=chosen_subprotocol(websocket.headers))
    token = settings.token_from(websocket.headers, websocket.query_params)
    denied = foreign_origin(websocket, settings) or settings.denial(token, need)
    session = None
    if denied is None:
        try:
            session = manager_of(websocket).get(session_id)
        except SemanticMapsError as error:
            denied = (404, str(error))
    if denied is not None:
        event = ErrorEvent(session=session_id, socket_seq=0, reason=denied[1])
        await websocket.send_text(event.model_dump_json())
        await websocket.close(CLOSE_CODES[denied[0]], denied[1][:120])
    return session


async def _watch_client(websocket: WebSocket, queue: asyncio.Queue) -> None:
    try:
        while (await websocket.receive())["type"] != "websocket.disconnect":
            pass  # the events socket takes no input
    finally:
        _offer(queue, GONE)


async def _take(
    session: Session, parsed: Input | Control, settings: Settings, input_seq: int | None
) -> Future:
    """Hand one input to the session: sensor messages are queued (their future fails if the
    worker refuses them), controls are awaited."""
    if isinstance(parsed, SENSOR_MESSAGES):
        return await run_in_threadpool(session.accept_input, parsed, input_seq)
    done: Future = Future()
    done.set_result(await worker.control(session, parsed, settings, input_seq))
    return done


@router.websocket("/events")
async def events(websocket: WebSocket, session_id: str) -> None:
    session = await _open(websocket, session_id, "reviewer")
    if session is None:
        return
    queue = session.hub.subscribe(asyncio.get_running_loop())
    watcher = asyncio.create_task(_watch_client(websocket, queue))
    try:
        hello = session.hub.make(SessionStateEvent, status=session.info(), socket_seq=0)
        await websocket.send_text(hello.model_dump_json())
        while (event := await queue.get()) is not GONE:
            if event is CLOSED:
                await websocket.close(1001, "session deleted")
                break
            await websocket.send_text(event.model_dump_json())
    finally:
        session.hub.unsubscribe(queue)
        watcher.cancel()


@router.websocket("/input")
async def input_(websocket: WebSocket, session_id: str) -> None:
    session = await _open(websocket, session_id, "guide")
    if session is None:
        return
    settings, loop = settings_of(websocket), asyncio.get_running_loop()
    replies: asyncio.Queue[ErrorEvent | AckEvent] = asyncio.Queue()
    sender = asyncio.create_task(_send_replies(websocket, replies))

    def reply(event: ErrorEvent | AckEvent) -> None:  # any thread
        with contextlib.suppress(RuntimeError):  # the loop is gone: so is the client
            loop.call_soon_threadsafe(replies.put_nowait, event)

    try:
        while (message := await websocket.receive())["type"] != "websocket.disconnect":
            text = message.get("text")
            raw = text if text is not None else message.get("bytes") or b""
            kind, number = None, None
            try:
                parsed, number = parse_numbered(raw, settings.max_message_bytes)
                kind = parsed.type
                taken = await _take(session, parsed, settings, number)
            except (TimeoutError, SemanticMapsError) as error:
                reason = str(error) or "the session did not answer in time"
                reply(session.error_event(reason, kind).model_copy(update={"input_seq": number}))
            else:
                taken.add_done_callback(partial(_answer, session, reply, kind, number))
    finally:
        sender.cancel()


def _answer(
    session: Session,
    reply: Callable[[ErrorEvent | AckEvent], None],
    kind: str | None,
    number: int | None,
    done: Future,
) -> None:
    """Once the worker is done with an input: its refusal, or its ack if it is numbered."""
    error = done.exception()
    if error is not None:
        reply(session.error_event(str(error), kind).model_copy(update={"input_seq": number}))
    elif number is not None:
        duplicate = done.result() == DUPLICATE
        reply(session.hub.make(AckEvent, input_seq=number, duplicate=duplicate))


async def _send_replies(websocket: WebSocket, replies: asyncio.Queue) -> None:
    """Send refusals and acks back on the input socket, in order (a task beside the reader)."""
    with contextlib.suppress(WebSocketDisconnect, RuntimeError):
        for k in itertools.count():  # replies are numbered per socket, outside the events'
            event = (await replies.get()).model_copy(update={"socket_seq": k})
            await websocket.send_text(event.model_dump_json())
