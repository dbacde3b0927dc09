"""The guide's microphone: the push-to-talk page (``/guide``) and its speech websocket.

``/ws/sessions/{id}/speech`` (guide token) takes, per utterance, a text message
``{"type": "start", "auto_apply_above": 0.8}`` (the threshold optional: without it nothing
is applied before the guide says so), binary frames of 16 kHz mono 16-bit little-endian
PCM while the button is held, and ``{"type": "stop"}``. It answers ``{"type":
"transcript", "alternatives": [...], "choice": {...}, "applied": bool, "decode_s": ...}``
at once. The guide may then send ``{"type": "apply", "text": "..."}`` (the transcript,
corrected or not) or ``{"type": "cancel"}``. An applied utterance goes to the session as
an utterance input with ``source: "speech"`` and the n-best (a correction first, as
``model: "typed"``), journaled like every input; the session's events socket tells what
became of it. Anything wrong (a frame outside start/stop, half a
sample, more than ``MAX_UTTERANCE_S`` of audio, unknown JSON) gets ``{"type": "error",
"reason": ...}`` and the socket stays open.

One recognizer serves the app (pocketsphinx models load once, on the first speech socket);
utterances are decoded one at a time. Before each utterance its language model takes in
the labels the session has learned.
"""

from __future__ import annotations

import asyncio
import json
import time
from pathlib import Path
from typing import Any

from fastapi import APIRouter, HTTPException, WebSocket
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import FileResponse
from starlette.applications import Starlette

from app.server.auth import foreign_origin, manager_of, settings_of
from app.session.protocol import UtteranceInput
from app.session.session import Session
from app.settings import chosen_subprotocol
from core.errors import SemanticMapsError
from core.speech.recognizer import Recognizer, Stream
from core.speech.transcript import Alternative, Choice, best_understood
from core.tours.format import MAX_ALTERNATIVE_CHARS, MAX_ALTERNATIVES, SpokenAlternative

MAX_UTTERANCE_S = 30.0
STATIC = Path(__file__).resolve().parents[1] / "static" / "guide"
PAGES = {
    "guide.js": "text/javascript",
    "capture.js": "text/javascript",
    "vad.js": "text/javascript",
    "guide.css": "text/css",
}
_RECOGNIZER_LOCK = asyncio.Lock()

router = APIRouter()


@router.get("/guide", include_in_schema=False)
async def guide_page() -> FileResponse:
    """The push-to-talk page; it reads ``session`` and ``token`` from its own URL."""
    return FileResponse(STATIC / "index.html", media_type="text/html")


@router.get("/guide/{name}", include_in_schema=False)
async def guide_asset(name: str) -> FileResponse:
    if name not in PAGES:
        raise HTTPException(status_code=404, detail=f"no guide page file {name!r}")
    return FileResponse(STATIC / name, media_type=PAGES[name])


async def recognizer_of(app: Starlette) -> Recognizer:
    """The app's recognizer, built (off the event loop) by the first caller."""
    async with _RECOGNIZER_LOCK:
        recognizer: Recognizer | None = getattr(app.state, "speech_recognizer", None)
        if recognizer is None:
            recognizer = await run_in_threadpool(Recognizer)
            app.state.speech_recognizer = recognizer
        return recognizer


@router.websocket("/ws/sessions/{session_id}/speech")
async def speech(websocket: WebSocket, session_id: str) -> None:
    session = await _open(websocket, session_id)
    if session is None:
        return
    talk = _Utterance(session, await recognizer_of(websocket.app))
    try:
        while (message := await websocket.receive())["type"] != "websocket.disconnect":
            try:
                reply = await talk.take(dict(message))
            except SemanticMapsError as error:
                await talk.abandon()
                reply = {"type": "error", "reason": str(error)}
            if reply is not None:
                await websocket.send_text(json.dumps(reply))
    finally:
        await talk.abandon()


async def _open(websocket: WebSocket, session_id: str) -> Session | None:
    """Accept, then check the Origin, the guide token (header, subprotocol or query) and the
    session, as the other session sockets do; on refusal an error and a close."""
    settings = settings_of(websocket)
    await websocket.accept(subprotocol=chosen_subprotocol(websocket.headers))
    token = settings.token_from(websocket.headers, websocket.query_params)
    denied = foreign_origin(websocket, settings) or settings.denial(token, "guide")
    if denied is None:
        try:
            return manager_of(websocket).get(session_id)
        except SemanticMapsError as error:
            denied = (404, str(error))
    await websocket.send_text(json.dumps({"type": "error", "reason": denied[1]}))
    await websocket.close({401: 4401, 403: 4403, 404: 4404}[denied[0]], denied[1][:120])
    return None


class SpeechProtocolError(SemanticMapsError):
    """A speech socket message out of place or malformed."""


class _Utterance:
    """The state of one speech socket: the utterance being spoken and the last transcript."""

    def __init__(self, session: Session, recognizer: Recognizer) -> None:
        self.session, self.recognizer = session, recognizer
        self.stream: Stream | None = None
        self.auto_apply_above: float | None = None
        self.pending: Choice | None = None
        self.heard: tuple[Alternative, ...] = ()

    async def take(self, message: dict[str, Any]) -> dict[str, Any] | None:
        """Handle one websocket message; the reply to send, if any."""
        if message.get("bytes") is not None:
            await self._feed(message["bytes"])
            return None
        command = _command(message.get("text") or "")
        kind = command.get("type")
        if kind == "start":
            return await self._start(command.get("auto_apply_above"))
        if kind == "stop":
            return await self._stop()
        if kind == "apply":
            return await self._apply(command.get("text"))
        if kind == "cancel":
            await self.abandon()
            self.pending, self.heard = None, ()
            return {"type": "cancelled"}
        raise SpeechProtocolError(f"unknown message type {kind!r} (start, stop, apply, cancel)")

    async def abandon(self) -> None:
        """Drop the utterance being spoken, releasing the recognizer."""
        if self.stream is not None:
            stream, self.stream = self.stream, None
            await run_in_threadpool(stream.__exit__, None, None, None)

    async def _start(self, threshold: object) -> dict[str, Any]:
        if self.stream is not None:
            raise SpeechProtocolError("'start' while an utterance is open: send 'stop' first")
        if threshold is not None and not (
            isinstance(threshold, int | float) and 0.0 <= threshold <= 1.0
        ):
            raise SpeechProtocolError("auto_apply_above must be a number in [0, 1]")
        self.auto_apply_above = None if threshold is None else float(threshold)
        vocabulary = self.session.published.snapshot.vocabulary
        await run_in_threadpool(self.recognizer.set_vocabulary, vocabulary)
        self.stream = await run_in_threadpool(self.recognizer.stream().__enter__)
        return {"type": "listening"}

    async def _feed(self, pcm: bytes) -> None:
        if self.stream is None:
            raise SpeechProtocolError("audio before 'start'")
        await run_in_threadpool(self.stream.feed, pcm)
        if self.stream.duration_s > MAX_UTTERANCE_S:
            raise SpeechProtocolError(f"more than {MAX_UTTERANCE_S:g} s of audio in one utterance")

    async def _stop(self) -> dict[str, Any]:
        if self.stream is None:
            raise SpeechProtocolError("'stop' without 'start'")
        started = time.perf_counter()
        stream = self.stream
        try:
            transcript = await run_in_threadpool(stream.finish)
        finally:
            await self.abandon()
        choice = best_understood(transcript.alternatives)
        threshold = self.auto_apply_above
        applied = (
            choice is not None
            and choice.result.understood
            and threshold is not None
            and choice.alternative.confidence >= threshold
        )
        self.pending = None if applied else choice
        self.heard = transcript.alternatives
        if applied and choice is not None:
            await self._submit(choice.alternative.text)
        return transcript.to_json() | {
            "type": "transcript",
            "choice": choice.to_json() if choice else None,
            "applied": applied,
            "decode_s": round(time.perf_counter() - started, 3),
        }

    async def _apply(self, text: object) -> dict[str, Any]:
        if self.pending is None and text is None:
            raise SpeechProtocolError("nothing to apply: no transcript waiting")
        if text is None and self.pending is not None:
            text = self.pending.alternative.text
        if not isinstance(text, str) or not text.strip():
            raise SpeechProtocolError("'apply' needs the utterance's text")
        await self._submit(text)
        self.pending = None
        return {"type": "applied", "text": text}

    async def _submit(self, text: str) -> None:
        """Send ``text`` with the n-best heard (confidences as the guide saw them). A ``text``
        other than the engine's own pick goes first as the guide's (``model: "typed"``): the
        session acts on it and journals what was heard too."""
        heard = [
            SpokenAlternative(text=a.text, confidence=round(a.confidence, 4), model=a.model)
            for a in self.heard
            if len(a.text) <= MAX_ALTERNATIVE_CHARS
        ]
        engine_pick = best_understood(self.heard)
        if heard and (engine_pick is None or text != engine_pick.alternative.text):
            heard = [SpokenAlternative(text=text, confidence=1.0, model="typed"), *heard]
        self.heard = ()  # sent with this utterance: a later 'apply' needs a new transcript
        try:
            message = UtteranceInput(
                text=text, source="speech", alternatives=heard[:MAX_ALTERNATIVES]
            )
        except ValueError as error:
            raise SpeechProtocolError(f"not an utterance: {error}") from error
        await run_in_threadpool(self.session.accept_input, message)


def _command(text: str) -> dict[str, Any]:
    try:
        command = json.loads(text)
    except json.JSONDecodeError as error:
        raise SpeechProtocolError(f"not JSON: {error.msg}") from error
    if not isinstance(command, dict):
        raise SpeechProtocolError("a speech socket message is a JSON object")
    return command
