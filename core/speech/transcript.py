"""What the recognizer heard: an n-best list with confidences, and the one to act on.

An alternative's ``confidence`` comes from the decoder (``core.speech.hypotheses``).
``best_understood`` is the engine's choice for a spoken utterance: the most confident
alternative the parser understands, or the first when none is understood (recorded, so
the guide can correct it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from core.language.parser import ParseResult, parse

Model = Literal["domain", "general", "typed"]


@dataclass(frozen=True)
class Alternative:
    """One hypothesis: its words, its confidence in [0, 1], the model that produced it."""

    text: str
    confidence: float
    model: Model = "domain"

    def to_json(self) -> dict:
        return {"text": self.text, "confidence": round(self.confidence, 4), "model": self.model}


@dataclass(frozen=True)
class Transcript:
    """The n-best of one clip, most confident first; ``duration_s`` of audio decoded."""

    alternatives: tuple[Alternative, ...]
    duration_s: float

    @property
    def best(self) -> Alternative | None:
        """The decoder's first choice, None when nothing was heard."""
        return self.alternatives[0] if self.alternatives else None

    def to_json(self) -> dict:
        return {
            "alternatives": [alternative.to_json() for alternative in self.alternatives],
            "duration_s": round(self.duration_s, 3),
        }


@dataclass(frozen=True)
class Choice:
    """The alternative acted on (``index`` into the n-best) and its parse."""

    index: int
    alternative: Alternative
    result: ParseResult

    def to_json(self) -> dict:
        return {
            "index": self.index,
            "alternative": self.alternative.to_json(),
            "parse": self.result.to_json(),
        }


def best_understood(alternatives: tuple[Alternative, ...]) -> Choice | None:
    """The most confident alternative the parser understands, else the first; None if empty.

    Among equally confident alternatives the earlier (the decoder's better path) wins.
    """
    if not alternatives:
        return None
    results = [parse(alternative.text) for alternative in alternatives]
    understood = [i for i, result in enumerate(results) if result.understood]
    index = max(understood, key=lambda i: (alternatives[i].confidence, -i)) if understood else 0
    return Choice(index, alternatives[index], results[index])
