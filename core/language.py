"""Reading egocentric descriptions: "this is the gym", "we are in the elevator lobby".

The full parser (spatial description clauses, allocentric relations) comes with the
grounding model; this module gives the engine the egocentric forms of paper 4.3 and the
seam where allocentric grounding plugs in (``LabelGrounder``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Protocol

_EGOCENTRIC = re.compile(
    r"^(?:(?:okay|ok|so|um|uh|and|now|alright|well)[\s,]+)*"
    r"(?:this\s+is|this's|here\s+is|here's|we\s+are\s+(?:back\s+)?(?:in|at)|we're\s+(?:in|at)|"
    r"welcome\s+(?:back\s+)?to|you\s+are\s+(?:in|at)|you're\s+(?:in|at))\s+"
    r"(?:the\s+|a\s+|an\s+|our\s+)?(?P<label>[a-z0-9' -]+?)(?:\s+again)?$")


@dataclass(frozen=True)
class Description:
    """What an utterance says: a figure label, egocentric (here) or not understood."""

    text: str
    label: str | None
    egocentric: bool
    reason: str | None = None


def normalize(text: str) -> str:
    """Lower case, straight quotes, punctuation dropped, spaces collapsed."""
    text = text.lower().replace("\u2019", "'")
    text = re.sub(r"[^a-z0-9' -]+", " ", text)
    return re.sub(r"\s+", " ", text).strip()


def read_egocentric(text: str) -> Description:
    """The label of an egocentric description, or not understood with a reason."""
    match = _EGOCENTRIC.match(normalize(text))
    if match is None:
        return Description(text, None, False, "not an egocentric description "
                           "(\"this is the X\", \"we are in the X\", \"welcome to the X\")")
    return Description(text, match.group("label").strip(), True)


class LabelGrounder(Protocol):
    """Turns a non-egocentric description into label likelihoods on a particle's nodes."""

    def ground(self, particle: object, description: Description, robot_node: int) -> bool:
        """Apply it to the particle now; False when it cannot be grounded yet."""


class NoAllocentricGrounding:
    """Null grounder: allocentric language is not used (egocentric only, and the baseline)."""

    def ground(self, particle: object, description: Description, robot_node: int) -> bool:
        return False
