"""The two websockets: ``/ws/sessions/{id}/input`` (guide: sensor messages, utterances,
control; a bad message gets an ``error`` event and the socket stays open) and
``/ws/sessions/{id}/events`` (guides and reviewers: the session's typed events).

A refused socket is accepted, sent one ``error`` event and closed with 4401, 4403 or 4404.
"""

from __future__ import annotations

import asyncio

from fastapi import APIRouter, WebSocket
from fastapi.concurrency import run_in_threadpool

from app.server import worker
from app.server.auth import manager_of, settings_of
from app.session.events import CLOSED, GONE, _offer
from app.session.protocol import ErrorEvent, InputMessage, SessionStateEvent, parse_input
from app.session.session import Session
from app.settings import Role, Settings
from core.errors import SemanticMapsError
from core.tours.format import OdometryMessage, ScanMessage, UtteranceMessage

SENSOR_MESSAGES = (OdometryMessage, ScanMessage, UtteranceMessage)
CLOSE_CODES = {401: 4401, 403: 4403, 404: 4404}

router = APIRouter(prefix="/ws/sessions/{session_id}")


async def _open(websocket: WebSocket, session_id: str, need: Role) -> Session | None:
    """Accept, then check the token and the session; on refusal an error event and a close."""
    settings = settings_of(websocket)
    await websocket.accept()
    denied = settings.denial(settings.token_from(websocket.headers, websocket.query_params), need)
    session = None
    if denied is None:
        try:
            session = manager_of(websocket).get(session_id)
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


async def _take(session: Session, parsed: InputMessage, settings: Settings) -> None:
    if isinstance(parsed, SENSOR_MESSAGES):
        await run_in_threadpool(session.accept_input, parsed)
        return
    await worker.control(session, parsed, settings)


@router.websocket("/events")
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


@router.websocket("/input")
async def input_(websocket: WebSocket, session_id: str) -> None:
    session = await _open(websocket, session_id, "guide")
    settings = settings_of(websocket)
    while session is not None:
        message = await websocket.receive()
        if message["type"] == "websocket.disconnect":
            break
        raw = (
            message.get("text") if message.get("text") is not None else message.get("bytes") or b""
        )
        kind = None
        try:
            parsed = parse_input(raw, settings.max_message_bytes, session.last_input_t)
            kind = parsed.type
            await _take(session, parsed, settings)
        except (TimeoutError, SemanticMapsError) as error:
            reason = str(error) or "the session did not answer in time"
            await websocket.send_text(session.error_event(reason, kind).model_dump_json())
