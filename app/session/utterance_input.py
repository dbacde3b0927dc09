"""An utterance as the guide sends it: typed, or transcribed with its n-best.

A transcribed utterance (``source: "speech"``) may carry the recognizer's ``confidence``
and its n-best ``alternatives``. When the session stamps it, the engine chooses the one to
act on (``choose``) and records which: ``text`` becomes the chosen alternative's, ``chosen``
its index, ``confidence`` its confidence. ``protocol`` re-exports ``UtteranceInput``.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from app.session.limits import MAX_UTTERANCE_CHARS
from core.speech.transcript import Alternative, best_understood
from core.tours.format import (
    MAX_ALTERNATIVES,
    SpokenAlternative,
    UtteranceMeaning,
    UtteranceMessage,
)


class UtteranceInput(BaseModel):
    """What a guide said or typed; without ``t`` the session stamps it with its own clock
    (the time of the last message it applied) when the worker applies it."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    type: Literal["utterance"] = "utterance"
    t: float | None = Field(default=None, description="time (s); None: when it is applied")
    text: str = Field(max_length=MAX_UTTERANCE_CHARS)
    source: Literal["typed", "speech"] = "typed"
    meaning: UtteranceMeaning | None = None
    confidence: float | None = Field(
        default=None, ge=0.0, le=1.0, description="speech: the recognizer's confidence in text"
    )
    alternatives: list[SpokenAlternative] = Field(
        default=[],
        max_length=MAX_ALTERNATIVES,
        description="speech: the n-best, most confident first; the engine acts on one of them",
    )

    @model_validator(mode="after")
    def _speech_only(self) -> UtteranceInput:
        if (self.alternatives or self.confidence is not None) and self.source != "speech":
            raise ValueError("confidence and alternatives need source 'speech'")
        return self

    def stamped(self, t: float) -> UtteranceMessage:
        """The tour format's utterance at time ``t`` (s), with the engine's choice made."""
        fields: dict[str, Any] = self.model_dump(exclude={"type", "t"})
        if self.alternatives:
            index = choose(self.alternatives)
            picked = self.alternatives[index]
            fields |= {"text": picked.text, "confidence": picked.confidence, "chosen": index}
        return UtteranceMessage.model_validate({**fields, "t": t})


def choose(alternatives: list[SpokenAlternative]) -> int:
    """The alternative to act on: the guide's correction (``model: "typed"``) if there is
    one, else ``best_understood``'s (the most confident one the parser understands)."""
    typed = [i for i, alternative in enumerate(alternatives) if alternative.model == "typed"]
    if typed:
        return typed[0]
    heard = tuple(Alternative(a.text, a.confidence, a.model) for a in alternatives)
    choice = best_understood(heard)
    return 0 if choice is None else choice.index
