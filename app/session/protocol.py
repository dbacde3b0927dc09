"""The server's wire protocol, typed once: websocket input, events, and the REST bodies.

Every websocket message is one JSON object tagged by ``type``. Input (``/ws/sessions/{id}/
input``) is a sensor message of the tour format (odometry, scan, utterance: the models of
``core.tours.format``) or a control message; events (``/ws/sessions/{id}/events``) report
what the session did. ``docs/protocol.md`` explains them; ``docs/protocol.schema.json`` is
generated from these models (``semantic-maps schema --protocol``) and a test keeps it current.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, TypeAdapter, model_validator

# the control messages live in app.session.controls, re-exported: one protocol module
from app.session.controls import MAX_SPEED as MAX_SPEED
from app.session.controls import MIN_SPEED as MIN_SPEED
from app.session.controls import Control as Control
from app.session.controls import FinishControl as FinishControl
from app.session.controls import PauseControl as PauseControl
from app.session.controls import PlayControl as PlayControl
from app.session.controls import SeekControl as SeekControl
from app.session.controls import Speed as Speed
from app.session.controls import SpeedControl as SpeedControl
from app.session.controls import StepControl as StepControl
from app.session.controls import UndoControl as UndoControl
from app.session.controls import _Model as _Model
from app.session.controls import speed_factor as speed_factor
from app.session.errors import ProtocolError as ProtocolError  # re-exported for callers
from app.session.utterance_input import UtteranceInput as UtteranceInput  # re-exported
from core.config import Mode
from core.tours.format import (
    OdometryMessage,
    ScanMessage,
    TourHeader,
    UtteranceMessage,
)

SCHEMA_PATH = Path(__file__).resolve().parents[2] / "docs" / "protocol.schema.json"
SessionState = Literal["paused", "playing", "finished", "live", "failed", "closed"]


def heard(message: Any, now: float | None, replay: bool) -> Any:
    """A message as a session applies it at its time ``now`` (s): an utterance without ``t``
    takes ``now``; during a replay an utterance is never before ``now``."""
    now = 0.0 if now is None else now
    if isinstance(message, UtteranceInput):
        message = message.stamped(now if message.t is None else message.t)
    if isinstance(message, UtteranceMessage) and replay:
        return message.model_copy(update={"t": max(message.t, now)})
    return message


SensorMessage = OdometryMessage | ScanMessage | UtteranceMessage
Input = OdometryMessage | ScanMessage | UtteranceMessage | UtteranceInput
InputMessage = Annotated[
    OdometryMessage | ScanMessage | UtteranceInput | Control, Field(discriminator="type")
]
INPUT_ADAPTER: TypeAdapter[InputMessage] = TypeAdapter(InputMessage)
INPUT_TYPES = (
    "odometry",
    "scan",
    "utterance",
    "play",
    "pause",
    "step",
    "seek",
    "speed",
    "finish",
    "undo",
)


# --- events ---


class SessionInfo(_Model):
    """Where a session is: also the body of REST session responses."""

    id: str
    kind: Literal["sample", "upload", "live"]
    tour: str
    mode: Mode = Field(default="semantic", description="the run of the session's engine")
    state: SessionState
    speed: Speed
    particles: int
    nodes: int = Field(description="nodes in the semantic engine's map")
    baseline_nodes: int | None = Field(description="nodes in the baseline's map (None: off)")
    t: float | None = Field(description="time of the last message fed (s)")
    message_index: int = Field(description="messages fed so far")
    messages_total: int | None = Field(description="messages in the tour file (None: live)")
    t_span: Annotated[list[float], Field(min_length=2, max_length=2)] | None = Field(
        description="first and last message times of the tour file (s)"
    )
    error: str | None = None


class _Event(_Model):
    session: str
    seq: int | None = Field(
        default=None,
        description="per-session broadcast counter: 0, 1, 2, ... with no gaps, so a gap is "
        "a dropped event; None on events sent to one socket only (acks, refusals, greetings)",
    )
    socket_seq: int | None = Field(
        default=None,
        description="per-socket counter of the events sent to that socket only (acks, "
        "refusals, greetings): 0, 1, 2, ...; None on broadcast events",
    )


class EdgeInfo(_Model):
    i: int
    j: int
    kind: Literal["temporal", "metric", "semantic"]
    particles: int = Field(description="how many particles hold this edge")


class NodeLabel(_Model):
    node: int
    label: str | None = Field(description="likeliest label; None: the distribution is the prior")
    probability: float


class NodeAddedEvent(_Event):
    type: Literal["node_added"] = "node_added"
    node: int
    t: float
    T_odom_node: tuple[float, float, float] = Field(description="odometry pose (x, y, theta)")
    points: int = Field(description="points in the node's local map")
    latency_ms: float
    loop_closures: int
    resampled: bool


class EdgesAddedEvent(_Event):
    """Edges that no particle held before this node, over all particles."""

    type: Literal["edges_added"] = "edges_added"
    node: int
    edges: list[EdgeInfo]


class LabelsChangedEvent(_Event):
    """Nodes whose likeliest label changed in the heaviest particle."""

    type: Literal["labels_changed"] = "labels_changed"
    node: int
    vocabulary: list[str]
    labels: list[NodeLabel]


class ResampledEvent(_Event):
    type: Literal["resampled"] = "resampled"
    node: int
    particles: int


class UtteranceEvent(_Event):
    """What became of an utterance: received now, then parsed when its node is finished."""

    type: Literal["utterance"] = "utterance"
    node: int | None
    t: float | None
    text: str
    status: Literal["received", "not_understood", "labelled", "queued", "grounded", "undone"]
    clauses: list[dict[str, Any]] = []
    detail: str = ""
    source: Literal["typed", "speech"] | None = Field(default=None, description="None: unknown")
    confidence: float | None = Field(default=None, description="speech: of the chosen text")
    chosen: int | None = Field(default=None, description="speech: index of the alternative")


class ErrorEvent(_Event):
    type: Literal["error"] = "error"
    reason: str
    message_type: str | None = Field(default=None, description="type of the offending input")
    input_seq: int | None = Field(default=None, description="the offending input's ``seq``")


class AckEvent(_Event):
    """Input socket: the input numbered ``input_seq`` was applied (and journaled)."""

    type: Literal["ack"] = "ack"
    input_seq: int
    duplicate: bool = Field(default=False, description="sent before: not applied again")


class SessionStateEvent(_Event):
    """Sent on subscribing and whenever the state changes; ``reset``: a seek re-ran the tour."""

    type: Literal["session_state"] = "session_state"
    status: SessionInfo
    reset: bool = False


Event = Annotated[
    NodeAddedEvent
    | EdgesAddedEvent
    | LabelsChangedEvent
    | ResampledEvent
    | UtteranceEvent
    | ErrorEvent
    | AckEvent
    | SessionStateEvent,
    Field(discriminator="type"),
]
EVENT_ADAPTER: TypeAdapter[Event] = TypeAdapter(Event)


# --- REST bodies ---


class CreateSession(_Model):
    """A session replays a sample tour (``tour``) or maps live input (``header``)."""

    tour: str | None = Field(default=None, description="a sample tour name, e.g. stata_floor1")
    header: TourHeader | None = Field(default=None, description="live input: the laser etc.")
    particles: int | None = Field(default=None, ge=1, le=1000)
    seed: int | None = None
    speed: Speed = 1.0
    play: bool = Field(default=False, description="start playing at once (replay sessions)")
    mode: Mode = Field(
        default="semantic",
        description="the session's run: semantic (language proposes edges and labels the "
        "map), labels (language only labels it, allocentric descriptions included) or "
        "baseline (egocentric labels only)",
    )
    baseline: bool = Field(default=True, description="run the baseline engine alongside")

    @model_validator(mode="after")
    def _one_source(self) -> CreateSession:
        if (self.tour is None) == (self.header is None):
            raise ValueError("give exactly one of tour (a sample tour name) and header (live)")
        return self


# --- schema ---


def protocol_json_schema() -> dict:
    """JSON Schema of the websocket input and of the events."""
    return {
        "title": "semantic-maps websocket protocol",
        "input": INPUT_ADAPTER.json_schema(),
        "event": EVENT_ADAPTER.json_schema(),
    }


def write_schema(path: Path = SCHEMA_PATH) -> Path:
    """Write ``protocol_json_schema()`` to ``path`` (``semantic-maps schema --protocol``)."""
    path.write_text(json.dumps(protocol_json_schema(), indent=1) + "\n", encoding="utf-8")
    return path
