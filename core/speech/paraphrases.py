"""Paraphrases of what a guide means, written from the meaning: the parser's yardstick.

Each entry is an utterance a guide might say (none of them in a parser test or a sample
tour) and the clauses it means, or none when the parser must refuse it (an instruction, a
question, chit-chat). Forms are written once with slots and filled with places round-robin,
so every form is tried on two different places; the hand-written refusals follow. Used by
``tests/language`` (accuracy and refusal precision) and the speech benchmark (the same
sentences spoken).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TypeVar

from core.language.clauses import Clause
from core.speech.paraphrase_forms import (
    ALLO_FORMS,
    DEICTIC_FORMS,
    DESCRIBED_FORMS,
    DISFLUENT_FORMS,
    EGO_FORMS,
    LANDMARKS,
    PLACES,
    POINTING_FORMS,
    REFUSALS,
    RUN_TOGETHER,
    SIDED_FORMS,
    WRITTEN,
)

T = TypeVar("T")


@dataclass(frozen=True)
class Meaning:
    """The parts of a clause a guide means: what is compared, not how it was said."""

    kind: str
    figure: str
    relation: str | None = None
    landmark: str | None = None
    side: str | None = None
    deictic: bool = False

    @classmethod
    def of(cls, clause: Clause) -> Meaning:
        """The meaning a parsed clause carries."""
        return cls(
            clause.kind,
            clause.figure,
            clause.relation,
            clause.landmark,
            clause.side,
            clause.landmark_deictic,
        )


@dataclass(frozen=True)
class Paraphrase:
    """An utterance, the clauses it means (empty: must be refused) and its form's family."""

    text: str
    meaning: tuple[Meaning, ...]
    family: str
    form: str = ""  # the template it was filled from (a written sentence: itself)


HALLS = (("hall", "hallway"), ("corridor", "hallway"), ("east wing", "east wing"))
_ALONG = ("down", "through", "at the end of")


def paraphrase_set() -> tuple[Paraphrase, ...]:
    """Every form filled twice, then the refusals; deterministic."""
    out: list[Paraphrase] = []
    for i, form in _twice(EGO_FORMS):
        x = PLACES[i % len(PLACES)]
        out.append(_entry(form, "egocentric", x=x, meaning=(Meaning("egocentric", x),)))
    for i, (form, relation) in _twice(DESCRIBED_FORMS):
        x, y = PLACES[i % len(PLACES)], LANDMARKS[i % len(LANDMARKS)]
        meaning = (Meaning("egocentric", x, relation, y),)
        out.append(_entry(form, "described", x=x, y=y, meaning=meaning))
    for i, (form, relation) in _twice(ALLO_FORMS):
        x, (y, y_label) = PLACES[i % len(PLACES)], _landmark_for(relation, i)
        meaning = (Meaning("allocentric", x, relation, y_label),)
        out.append(_entry(form, "allocentric", x=x, y=y, meaning=meaning))
    for i, (form, relation, landmark) in _twice(DEICTIC_FORMS):
        x = PLACES[(i + 3) % len(PLACES)]
        meaning = (Meaning("allocentric", x, relation, landmark, deictic=True),)
        out.append(_entry(form, "deictic", x=x, meaning=meaning))
    for i, (form, side) in _twice(POINTING_FORMS):
        x = PLACES[(i + 5) % len(PLACES)]
        meaning = (Meaning("allocentric", x, "near", "here", side, True),)
        out.append(_entry(form, "pointing", x=x, meaning=meaning))
    for i, (form, relation, side) in _twice(SIDED_FORMS):
        x, (y, y_label) = PLACES[(i + 1) % len(PLACES)], _landmark_for(relation, i)
        meaning = (Meaning("allocentric", x, relation, y_label, side),)
        out.append(_entry(form, "sided", x=x, y=y, meaning=meaning))
    out += _disfluent()
    out += _run_together()
    out += [Paraphrase(text, (), "refusal", text) for text in REFUSALS]
    out += [
        Paraphrase(text, tuple(_written(m) for m in meaning), "written", text)
        for text, meaning in WRITTEN
    ]
    return tuple(out)


def held_out_forms() -> frozenset[str]:
    """Every other form of each table and every other written sentence (odd positions):
    what the held-out speech benchmark speaks and the language model is built without.
    Deterministic, and the same share of every family."""
    tables: tuple[tuple[str | tuple[object, ...], ...], ...] = (
        EGO_FORMS,
        DESCRIBED_FORMS,
        ALLO_FORMS,
        DEICTIC_FORMS,
        POINTING_FORMS,
        SIDED_FORMS,
        DISFLUENT_FORMS,
        RUN_TOGETHER,
        WRITTEN,
    )
    return frozenset(
        row if isinstance(row, str) else str(row[0]) for table in tables for row in table[1::2]
    )


def _disfluent() -> list[Paraphrase]:
    out = []
    for i, (form, kind, relation) in _twice(DISFLUENT_FORMS):
        x = PLACES[(i + 2) % len(PLACES)]
        if kind == "ego":
            y = PLACES[(i + 3) % len(PLACES)]
            meaning = (Meaning("egocentric", x),)
        else:
            y, y_label = _landmark_for(str(relation), i)
            meaning = (Meaning("allocentric", x, relation, y_label),)
        out.append(_entry(form, "disfluent", x=x, y=y, meaning=meaning))
    return out


def _run_together() -> list[Paraphrase]:
    landmarks = (("down", "hallway"), ("past", "elevator"), ("past", "lobby"))
    out = []
    for i, form in _twice(RUN_TOGETHER):
        x, y = PLACES[i % len(PLACES)], PLACES[(i + 4) % len(PLACES)]
        relation, landmark = landmarks[i % len(landmarks)]
        meaning = (Meaning("egocentric", x), Meaning("allocentric", y, relation, landmark))
        out.append(_entry(form, "run-together", x=x, y=y, meaning=meaning))
    return out


def _twice(forms: tuple[T, ...]) -> list[tuple[int, T]]:
    """Each form twice, the second time with places three further on (another pair)."""
    return [(i + 3 * k, form) for k in (0, 1) for i, form in enumerate(forms)]


def _written(spec: str) -> Meaning:
    """ "ego X", "ego X|REL|Y", "allo X|REL|Y[|SIDE[|here]]", "point X[|SIDE]" as a meaning."""
    kind, _, rest = spec.partition(" ")
    parts = rest.split("|") + [""] * 4
    if kind == "point":
        return Meaning("allocentric", parts[0], "near", "here", parts[1] or None, True)
    side, deictic = parts[3] or None, parts[4] == "here"
    kind = "egocentric" if kind == "ego" else "allocentric"
    return Meaning(kind, parts[0], parts[1] or None, parts[2] or None, side, deictic)


def _landmark_for(relation: str, index: int) -> tuple[str, str]:
    """A landmark that suits the relation: a hall to go down, an object to be near."""
    if relation in _ALONG:
        return HALLS[index % len(HALLS)]
    landmark = LANDMARKS[index % len(LANDMARKS)]
    return landmark, landmark


def _entry(form: str, family: str, x: str, meaning: tuple[Meaning, ...], y: str = "") -> Paraphrase:
    text = form.format(x=x, y=y, X=x.upper(), x_cut=x[:3])
    return Paraphrase(text, meaning, family, form)
