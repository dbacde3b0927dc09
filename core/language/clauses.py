"""Spatial description clauses (SDCs), what ``core.language.parser`` reads utterances into.

An egocentric clause names the place the guide stands in (``figure``); an allocentric one
names a figure by its ``relation`` to a ``landmark``. Both may carry the direction the guide
gave (``side``: "left", "right", "ahead") and an egocentric one a relation that describes
the place without renaming it ("the kitchen near the big window"). ``landmark_deictic``
says the landmark is the guide's own place ("down this hall", "just past here").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal


@dataclass(frozen=True)
class Clause:
    """One SDC: a figure, and for allocentric clauses a relation to a landmark.

    An egocentric clause may carry a relation too: it describes the place it names.
    ``side`` is the direction the guide gave ("left", "right", "ahead", "behind"), and
    ``landmark_deictic`` says the landmark is the place the guide stands in.
    """

    kind: Literal["egocentric", "allocentric"]
    figure: str
    figure_type: str
    relation: str | None
    landmark: str | None
    landmark_type: str | None
    anticipatory_hint: bool = False
    side: str | None = None
    landmark_deictic: bool = False

    def to_json(self) -> dict:
        return {
            "kind": self.kind,
            "figure": self.figure,
            "relation": self.relation,
            "landmark": self.landmark,
            "figure_type": self.figure_type,
            "landmark_type": self.landmark_type,
            "anticipatory_hint": self.anticipatory_hint,
            "side": self.side,
            "landmark_deictic": self.landmark_deictic,
        }


@dataclass(frozen=True)
class ParseResult:
    """What an utterance says: its clauses, or why it was not understood."""

    text: str
    understood: bool
    reason: str | None
    clauses: tuple[Clause, ...]

    def to_json(self) -> dict:
        return {
            "text": self.text,
            "understood": self.understood,
            "reason": self.reason,
            "clauses": [clause.to_json() for clause in self.clauses],
        }
