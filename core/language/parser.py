"""Utterances to spatial description clauses (SDCs), paper section 4.3.1.

A small deterministic grammar over normalized tokens, not a statistical model. An
utterance is split into segments at sentence punctuation, commas, "and" and "then"; each
segment must be one of these forms (X, Y are noun phrases, REL a relation phrase from
``core.language.lexicon``, matched longest first):

* egocentric: "this is X", "here is X", "this room is X", "we are (back) in/at X",
  "you are in X", "welcome (back) to X". A trailing relation stays in the label
  ("this is the hallway by the stairs" names "hallway by the stairs", type "hallway").
* allocentric: "X is (located) REL Y", inverted "REL Y is X", existential
  "there is X REL Y" (``anticipatory_hint=True``: it introduces a place the robot has
  probably not seen), and an elided "... and REL Y" that reuses the previous figure.

If any segment cannot be read the whole utterance is not understood, with a reason that
names the segment: the parser never guesses. Segmenting and contractions live in
``core.language.segments``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Literal

from core.language.lexicon import (
    RELATION_MODIFIERS,
    canonical_label,
    label_type,
    match_relation,
    tokens,
)
from core.language.segments import split_segments, starts_relation

COPULAS = frozenset({"is", "are", "lies", "sits"})
PRONOUNS = frozenset(
    {
        "it",
        "this",
        "that",
        "these",
        "those",
        "here",
        "there",
        "they",
        "them",
        "you",
        "we",
        "us",
        "me",
        "one",
        "where",
        "what",
        "which",
    }
)
IMPERATIVES = frozenset(
    {
        "turn",
        "go",
        "walk",
        "take",
        "head",
        "continue",
        "follow",
        "enter",
        "exit",
        "pass",
        "make",
        "keep",
        "proceed",
        "cross",
        "bear",
        "face",
        "leave",
        "stop",
        "move",
        "drive",
        "look",
        "veer",
        "get",
    }
)
_EGO_SUBJECTS = (
    ("this",),
    ("here",),
    ("this", "here"),
    ("this", "room"),
    ("this", "place"),
    ("this", "area"),
)
_RELATIVE = frozenset(
    {"where", "which", "that", "who", "whose", "when", "while", "until", "because"}
)
_SIDE = re.compile(r"\s+(?:on|to)\s+(?:the\s+|your\s+)?(?:left|right)(?:\s+hand)?(?:\s+side)?$")
_FORMS = (
    "expected 'this is the X', 'we are in the X', 'the X is <relation> the Y', "
    "'<relation> the Y is the X' or 'there is a X <relation> the Y'"
)


@dataclass(frozen=True)
class Clause:
    """One SDC: a figure, and for allocentric clauses a relation to a landmark."""

    kind: Literal["egocentric", "allocentric"]
    figure: str
    figure_type: str
    relation: str | None
    landmark: str | None
    landmark_type: str | None
    anticipatory_hint: bool = False

    def to_json(self) -> dict:
        return {
            "kind": self.kind,
            "figure": self.figure,
            "relation": self.relation,
            "landmark": self.landmark,
            "figure_type": self.figure_type,
            "landmark_type": self.landmark_type,
            "anticipatory_hint": self.anticipatory_hint,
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


def parse(text: str) -> ParseResult:
    """Parse an utterance into clauses; understood=False with a reason when it cannot."""
    segments = split_segments(text)
    if not segments:
        reason = "empty utterance" if not tokens(text) else "only fillers, no description"
        return ParseResult(text, False, reason, ())
    clauses: list[Clause] = []
    for words in segments:
        read = read_segment(words, clauses[-1] if clauses else None)
        if isinstance(read, str):
            return ParseResult(text, False, f"cannot read '{' '.join(words)}': {read}", ())
        clauses.append(read)
    return ParseResult(text, True, None, tuple(clauses))


def read_segment(words: list[str], previous: Clause | None = None) -> Clause | str:
    """One segment's clause, or the reason it cannot be read."""
    if words[:2] == ["welcome", "to"] or words[:3] == ["welcome", "back", "to"]:
        return _egocentric(words[words.index("to") + 1 :])
    copula = next((i for i, word in enumerate(words) if word in COPULAS and i > 0), None)
    if copula is None:
        if previous is not None and previous.kind == "allocentric" and match_relation(words, 0):
            return _allocentric(words, previous.figure, hint=previous.anticipatory_hint)
        if words[0] in IMPERATIVES:
            return "an instruction (imperative), not a description of a place"
        return f"not a place description: {_FORMS}"
    left, right = words[:copula], words[copula + 1 :]
    if tuple(left) in _EGO_SUBJECTS:
        return _egocentric(right)
    if left in (["we"], ["you"]):
        return _located_in(right)
    if left == ["there"]:
        return _existential(right)
    skip = next((i for i, word in enumerate(left) if word not in RELATION_MODIFIERS), 0)
    inverted = match_relation(left, skip)
    if inverted:
        landmark, existential = left[skip + inverted[1] :], left[-1:] == ["there"]
        return _clause(
            right, inverted[0], landmark[:-1] if existential else landmark, hint=existential
        )
    if left[0] in IMPERATIVES:
        return "an instruction (imperative), not a description of a place"
    return _allocentric(right, left)


def _allocentric(rest: list[str], figure: list[str] | str, hint: bool = False) -> Clause | str:
    start = 0
    while start < len(rest) and rest[start] in RELATION_MODIFIERS:
        start += 1
    relation = match_relation(rest, start)
    if relation is None:
        return (
            f"no supported spatial relation in '{' '.join(rest) or '(nothing)'}' "
            "(down, through, near, across, past, beyond, next to, away from, at the end of)"
        )
    return _clause(figure, relation[0], rest[start + relation[1] :], hint)


def _existential(rest: list[str]) -> Clause | str:
    for index in range(1, len(rest)):
        relation = match_relation(rest, index)
        if relation:
            figure = rest[:index]
            while figure and figure[-1] in RELATION_MODIFIERS:
                figure = figure[:-1]
            return _clause(figure, relation[0], rest[index + relation[1] :], hint=True)
    return "'there is' without a relation: expected 'there is a X <relation> the Y'"


def _clause(
    figure: list[str] | str, relation: str, landmark: list[str], hint: bool = False
) -> Clause | str:
    figure_label = figure if isinstance(figure, str) else _noun_phrase(figure, "figure")
    landmark_label = _noun_phrase(landmark, "landmark")
    if landmark_label == "!no landmark":
        landmark_label = f"!the relation '{relation}' has no landmark"
    for label in (figure_label, landmark_label):
        if label.startswith("!"):
            return label[1:]
    return Clause(
        "allocentric",
        figure_label,
        label_type(figure_label),
        relation,
        landmark_label,
        label_type(landmark_label),
        hint,
    )


def _egocentric(words: list[str]) -> Clause | str:
    if match_relation(words, 0):
        return "says where this place is, not what it is called"
    label = _noun_phrase(words, "label")
    if label.startswith("!"):
        return label[1:]
    return Clause("egocentric", label, label_type(label), None, None, None)


def _located_in(words: list[str]) -> Clause | str:
    while words and words[0] in ("back", "now", "finally", "currently"):
        words = words[1:]
    if words and words[0] in ("in", "at", "inside", "entering"):
        return _egocentric(words[1:])
    return "'we are' / 'you are' must be followed by 'in' or 'at' a place"


def _noun_phrase(words: list[str], role: str) -> str:
    """The canonical label, or '!' + a reason when the words do not name a place.

    A relative clause ("the hall where you ...") and a trailing side ("on the left") are
    not part of the place's name and are cut off.
    """
    cut = next((i for i, word in enumerate(words) if word in _RELATIVE and i > 0), len(words))
    label = canonical_label(_SIDE.sub("", " ".join(words[:cut])))
    if not label:
        return f"!no {role}"
    if label in PRONOUNS:
        return f"!the {role} '{label}' is a pronoun, not a place name"
    if any(word in COPULAS for word in label.split()):
        return f"!the {role} '{label}' is not a noun phrase"
    if starts_relation(label.split(), 0):
        return f"!the {role} '{label}' starts with a relation, not a place name"
    return label
