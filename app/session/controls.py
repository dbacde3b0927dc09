"""The input socket's control messages (and the replay speed they take), typed once.

Part of the wire protocol (``app.session.protocol`` re-exports them): each is one JSON
object tagged by ``type``, sent on ``/ws/sessions/{id}/input`` or made by a REST route.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

MIN_SPEED, MAX_SPEED = 0.1, 100.0  # the viewer's slider spans 0.25-16


def _speed_in_range(value: float | str) -> float | str:
    if value != "max" and not (value == 0 or MIN_SPEED <= float(value) <= MAX_SPEED):
        raise ValueError(f"a speed is 0 or 'max' (as fast as possible) or {MIN_SPEED}-{MAX_SPEED}")
    return value


Speed = Annotated[
    float | Literal["max"],
    AfterValidator(_speed_in_range),
    Field(description=f"tour seconds per second, {MIN_SPEED}-{MAX_SPEED}; 0 or 'max': at once"),
]


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


# --- input: control messages (sensor messages are the tour format's own models) ---


class PlayControl(_Model):
    """Replay sessions: play the tour at the session's speed."""

    type: Literal["play"] = "play"


class PauseControl(_Model):
    type: Literal["pause"] = "pause"


class StepControl(_Model):
    """Replay sessions: pause, then feed messages until ``nodes`` more nodes are in the map."""

    type: Literal["step"] = "step"
    nodes: int = Field(default=1, ge=1, le=100_000)


class SeekControl(_Model):
    """Replay sessions: go to a node index or a tour time (re-run from the start if behind)."""

    type: Literal["seek"] = "seek"
    node: int | None = Field(default=None, ge=0)
    t: float | None = None

    @model_validator(mode="after")
    def _one_target(self) -> SeekControl:
        if (self.node is None) == (self.t is None):
            raise ValueError("give exactly one of node and t")
        return self

    def behind(self, nodes: int, t: float | None) -> bool:
        """Whether the target lies before a map of ``nodes`` nodes fed until time ``t``."""
        if self.node is not None:
            return nodes > self.node
        return t is not None and self.t is not None and self.t < t

    def reached(self, nodes: int, next_t: float | None) -> bool:
        """Whether a map of ``nodes`` nodes holds the target node, or the next message (at
        ``next_t``; None: there is none) is after the target time."""
        if self.node is not None:
            return nodes > self.node
        return next_t is None or self.t is None or next_t > self.t


def speed_factor(speed: float | str) -> float:
    """A speed as a number; 0 and "max" mean as fast as possible (inf)."""
    return math.inf if speed in ("max", 0, 0.0) else float(speed)


class SpeedControl(_Model):
    """Replay pacing: message time x factor; 0 or "max" plays as fast as possible."""

    type: Literal["speed"] = "speed"
    factor: Speed


class FinishControl(_Model):
    """Live sessions: the tour is over; close the node still open."""

    type: Literal["finish"] = "finish"


class UndoControl(_Model):
    """Any session: take back the guide's last utterance not yet undone (its labels, its
    queued or grounded descriptions) in every run; an ``utterance`` event with status
    ``undone`` says which."""

    type: Literal["undo"] = "undo"


Control = (
    PlayControl
    | PauseControl
    | StepControl
    | SeekControl
    | SpeedControl
    | FinishControl
    | UndoControl
)
