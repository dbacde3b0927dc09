"""Utterances to spatial description clauses (SDCs), paper section 4.3.1.

A small deterministic grammar over normalized tokens, not a statistical model.
``core.language.segments`` cuts an utterance into segments and undoes disfluencies, repairs
and the many ways of saying the same thing; each segment must then be one of these forms
(X, Y are noun phrases, REL a relation phrase from ``core.language.lexicon``, matched
longest first, SIDE "on your left", "up ahead", "over there"):

* egocentric: "this is X", "here is X", "this hall is X", "we are (back) in/at X",
  "you are in X", "welcome (back) to X", "X is (right) here". A trailing relation describes
  the place without renaming it: "this is the kitchen near the big window" labels
  "kitchen", with the relation "near" to the landmark "big window" kept on the clause.
* allocentric: "X is (located) REL Y", inverted "REL Y is X", existential
  "there is X REL Y" (``anticipatory_hint=True``: it introduces a place the robot has
  probably not seen), and an elided "... and REL Y" that reuses the previous figure.
* pointing: "you see X SIDE", "X is SIDE", "there is the X": X is near where the guide
  stands (landmark "here", ``landmark_deictic``), an anticipatory hint.

Any clause keeps its SIDE (``side``). A deictic landmark ("this hall", "here", "this way")
is the place the guide stands in: ``landmark_deictic=True``, the landmark its type or
"here". A segment that reads as none of these is tried as two clauses run together
("this is the kitchen the gym is down the hall", a transcript without punctuation). If
any segment still cannot be read the whole utterance is not understood, with a reason that
names the segment: the parser never guesses.
"""

from __future__ import annotations

from dataclasses import replace

from core.language.clauses import Clause, ParseResult
from core.language.lexicon import (
    ARTICLES,
    IMPERATIVES,
    PRONOUNS,
    QUESTION_STARTS,
    TYPE_WORDS,
    WH_WORDS,
    canonical_label,
    label_type,
    match_relation,
    skip_modifiers,
    tokens,
)
from core.language.segments import split_segments, starts_relation, take_side

__all__ = ["Clause", "ParseResult", "parse", "read_segment"]

COPULAS = frozenset({"is", "are", "lies", "sits"})
_RELATIVE = frozenset(
    {"where", "which", "that", "who", "whose", "when", "while", "until", "because"}
)
_NOT_NAMES = frozenset(
    "very really so pretty quite not too great good nice cool amazing awesome fun fantastic "
    "wonderful interesting important beautiful lovely fine true wrong correct all everything "
    "nothing something big small huge new old my what where which who why how when".split()
)
_DEICTIC = (("this", "way"), ("where", "we", "are"), ("where", "we", "are", "standing"))
_HERE = "here"
_LINKS = frozenset("of with for on in at to from near by behind and or".split())
_SUBJECTS = frozenset({"i", "you", "we", "they", "it", "he", "she"})
_FORMS = (
    "expected 'this is the X', 'we are in the X', 'the X is <relation> the Y', "
    "'<relation> the Y is the X' or 'there is a X <relation> the Y'"
)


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
            split = _read_run_together(words, clauses[-1] if clauses else None)
            if split is None:
                return ParseResult(text, False, f"cannot read '{' '.join(words)}': {read}", ())
            clauses += split
        else:
            clauses.append(read)
    return ParseResult(text, True, None, tuple(clauses))


def read_segment(words: list[str], previous: Clause | None = None) -> Clause | str:
    """One segment's clause, or the reason it cannot be read."""
    words, side, pointed = take_side(words)
    words, second, _ = take_side(words)  # "up ahead on the left": the left, ahead
    side = second if side == "ahead" and second is not None else side
    if not words:
        return "only a direction, no place"
    read = _read(words, previous, pointed)
    if isinstance(read, Clause) and side is not None:
        return replace(read, side=side)
    return read


def _read(words: list[str], previous: Clause | None, pointed: bool) -> Clause | str:
    if words[0] in QUESTION_STARTS or (words[0] in WH_WORDS and words[1:2] != ["a"]):
        return "a question, not a description of a place"
    if words[0] == "welcome" and "to" in words[:4]:
        return _egocentric(words[words.index("to") + 1 :])
    if words[:2] == ["you", "see"]:
        return _existential(words[2:], pointed=True)
    seen = next((i for i in range(1, len(words)) if words[i : i + 2] == ["you", "see"]), None)
    if seen is not None and starts_relation(words, 0):  # "past the lab you'll see the gym"
        start = skip_modifiers(words, 0)
        relation = match_relation(words, start)
        assert relation is not None  # starts_relation said so
        return _clause(words[seen + 2 :], relation[0], words[start + relation[1] : seen], True)
    copula = next((i for i, word in enumerate(words) if word in COPULAS and i > 0), None)
    if copula is None:
        if previous is not None and previous.kind == "allocentric" and match_relation(words, 0):
            return _allocentric(words, previous.figure, hint=previous.anticipatory_hint)
        if words[0] in IMPERATIVES:
            return "an instruction (imperative), not a description of a place"
        return f"not a place description: {_FORMS}"
    left, right = words[:copula], words[copula + 1 :]
    if left == ["this"] or left == ["here"] or (left[0] == "this" and _is_place_word(left[1:])):
        return _egocentric(right)
    if left in (["we"], ["you"]):
        return _located_in(right)
    if left == ["there"]:
        return _existential(right, pointed)
    skip = skip_modifiers(left, 0)
    inverted = match_relation(left, skip)
    if inverted:
        landmark, existential = left[skip + inverted[1] :], left[-1:] == ["there"]
        return _clause(
            right, inverted[0], landmark[:-1] if existential else landmark, hint=existential
        )
    if left[0] in IMPERATIVES:
        return "an instruction (imperative), not a description of a place"
    if right[skip_modifiers(right, 0) :] == [_HERE]:
        return _egocentric(left)
    if pointed and not right:
        return _pointing(left)
    if right in (["this", "way"], ["down", "this", "way"]):
        return _clause(left, "down", [_HERE])
    return _allocentric(right, left)


def _read_run_together(words: list[str], previous: Clause | None) -> list[Clause] | None:
    """Two (or more) clauses said without a break, split where both halves read (and name
    places: a label starting "you ..." means the split cut a clause in two)."""
    for index in range(2, len(words) - 1):
        if words[index] not in ARTICLES | {"this", "here", "we", "there"}:
            continue
        first = read_segment(words[:index], previous)
        if isinstance(first, str) or not _names_places(first):
            continue
        second = read_segment(words[index:], first)
        if isinstance(second, Clause) and _names_places(second):
            return [first, second]
        rest = _read_run_together(words[index:], first)
        if rest is not None:
            return [first, *rest]
    return None


def _names_places(clause: Clause) -> bool:
    labels = (clause.figure, clause.landmark or "")
    return not any(label.split()[:1] and label.split()[0] in _SUBJECTS for label in labels)


def _allocentric(rest: list[str], figure: list[str] | str, hint: bool = False) -> Clause | str:
    start = skip_modifiers(rest, 0)
    relation = match_relation(rest, start)
    if relation is None:
        return (
            f"no supported spatial relation in '{' '.join(rest) or '(nothing)'}' "
            "(down, through, near, across, past, beyond, next to, away from, at the end of)"
        )
    return _clause(figure, relation[0], rest[start + relation[1] :], hint)


def _existential(rest: list[str], pointed: bool) -> Clause | str:
    for index in range(1, len(rest)):
        if starts_relation(rest, index):
            start = skip_modifiers(rest, index)
            relation = match_relation(rest, start)
            assert relation is not None  # starts_relation said so
            return _clause(rest[:index], relation[0], rest[start + relation[1] :], hint=True)
    if pointed or rest[:1] in (["the"], ["our"]):
        return _pointing(rest)
    return "'there is' without a relation: expected 'there is a X <relation> the Y'"


def _pointing(figure: list[str]) -> Clause | str:
    """What the guide shows from where they stand: X near here, not yet visited."""
    return _clause(figure, "near", [_HERE], hint=True)


def _clause(
    figure: list[str] | str, relation: str, landmark: list[str], hint: bool = False
) -> Clause | str:
    figure_label = figure if isinstance(figure, str) else _noun_phrase(figure, "figure")
    landmark_label, deictic = _landmark(landmark)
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
        label_type(landmark_label) or landmark_label,
        hint,
        landmark_deictic=deictic,
    )


def _landmark(words: list[str]) -> tuple[str, bool]:
    """The landmark's label and whether it is the guide's own place ("this hall", "here")."""
    bare = words[1:] if words[:1] == ["the"] else words
    if bare == [_HERE] or tuple(bare) in _DEICTIC:
        return _HERE, True
    if len(bare) > 1 and bare[0] in ("this", "these") and _is_place_word(bare[1:]):
        return canonical_label(" ".join(bare[1:])), True
    return _noun_phrase(words, "landmark"), False


def _egocentric(words: list[str]) -> Clause | str:
    if starts_relation(words, 0):
        return "says where this place is, not what it is called"
    if words[:1] and words[0] not in ARTICLES and words[0] in _NOT_NAMES:
        return f"'{' '.join(words)}' is not a place name"
    words = words[: next((i for i, w in enumerate(words) if w in _RELATIVE and i > 0), None)]
    if any(word in COPULAS for word in words):
        return "two clauses run together"
    head = next((i for i in range(1, len(words)) if starts_relation(words, i)), len(words))
    label = _noun_phrase(words[:head], "label")
    if label.startswith("!"):
        return label[1:]
    described = _described(label, words[head:])
    if described is None:
        return Clause("egocentric", label, label_type(label), None, None, None)
    return replace(described, kind="egocentric", anticipatory_hint=False)


def _described(label: str, rest: list[str]) -> Clause | None:
    """The relation a trailing phrase gives the place ("near the big window"), if it reads."""
    if not rest:
        return None
    start = skip_modifiers(rest, 0)
    relation = match_relation(rest, start)
    read = _clause(label, relation[0], rest[start + relation[1] :]) if relation else None
    return read if isinstance(read, Clause) else None


def _located_in(words: list[str]) -> Clause | str:
    while words and words[0] in ("back", "now", "finally", "currently", "here", "all"):
        words = words[1:]
    if words and words[0] in ("in", "at", "inside", "entering"):
        return _egocentric(words[1:])
    return "'we are' / 'you are' must be followed by 'in' or 'at' a place"


def _is_place_word(words: list[str]) -> bool:
    phrase = canonical_label(" ".join(words))
    return bool(phrase) and (phrase in TYPE_WORDS or phrase in ("place", "area", "space", "one"))


def _noun_phrase(words: list[str], role: str) -> str:
    """The canonical label, or '!' + a reason when the words do not name a place.

    A relative clause ("the hall where you ...") is not part of the place's name and is
    cut off.
    """
    cut = next((i for i, word in enumerate(words) if word in _RELATIVE and i > 0), len(words))
    label = canonical_label(" ".join(words[:cut]))
    if not label:
        return f"!no {role}"
    if label in PRONOUNS:
        return f"!the {role} '{label}' is a pronoun, not a place name"
    if any(word in COPULAS for word in label.split()):
        return f"!the {role} '{label}' is not a noun phrase"
    if starts_relation(label.split(), 0):
        return f"!the {role} '{label}' starts with a relation, not a place name"
    if role == "label" and _runs_together(label.split()):
        return f"!the {role} '{label}' runs two phrases together"
    return label


def _runs_together(words: list[str]) -> bool:
    """An article inside a name with no word before it that could link it: "kitchen the gym"."""
    return any(
        word in ARTICLES and words[i - 1] not in _LINKS and not words[i - 1].endswith("ing")
        for i, word in enumerate(words[1:], start=1)
    )
