"""The parser on how guides talk: a paraphrase set of new phrasings, trailing relations,
deictic landmarks, direction modifiers, transcripts without punctuation, refusals."""

from __future__ import annotations

import pytest

from core.language.parser import Clause, parse
from core.speech.paraphrases import Meaning, Paraphrase, paraphrase_set


def _meanings(text: str) -> tuple[Meaning, ...]:
    result = parse(text)
    return tuple(Meaning.of(clause) for clause in result.clauses) if result.understood else ()


@pytest.mark.parametrize("paraphrase", paraphrase_set(), ids=lambda p: p.text[:60])
def test_paraphrase_set_reads_as_meant(paraphrase: Paraphrase) -> None:
    assert _meanings(paraphrase.text) == paraphrase.meaning


def test_paraphrase_set_size_and_refusal_precision() -> None:
    items = paraphrase_set()
    assert len(items) >= 300
    assert len({p.text for p in items}) == len(items)
    refused = [p for p in items if not parse(p.text).understood]
    assert refused and all(not p.meaning for p in refused)
    assert sum(not p.meaning for p in items) >= 60


@pytest.mark.parametrize(
    "text",
    [
        "This is the kitchen near the big window",
        "this is the kitchen near the, big window",
        "this is the kitchen um near the big window",
    ],
)
def test_a_trailing_relation_describes_the_place_without_renaming_it(text: str) -> None:
    (clause,) = parse(text).clauses
    assert (clause.kind, clause.figure, clause.figure_type) == ("egocentric", "kitchen", "kitchen")
    assert (clause.relation, clause.landmark) == ("near", "big window")


def test_a_dangling_relation_keeps_only_the_label() -> None:
    (clause,) = parse("this is the kitchen near the").clauses
    assert (clause.figure, clause.relation, clause.landmark) == ("kitchen", None, None)


@pytest.mark.parametrize(
    ("text", "landmark"),
    [
        ("the gym is down this hall", "hallway"),
        ("there's a lounge at the end of this corridor", "hallway"),
        ("the lab is just past here", "here"),
        ("the lab is down this way", "here"),
    ],
)
def test_a_deictic_landmark_is_the_guides_place(text: str, landmark: str) -> None:
    (clause,) = parse(text).clauses
    assert clause.kind == "allocentric" and clause.landmark_deictic
    assert clause.landmark == landmark


@pytest.mark.parametrize(
    ("text", "side"),
    [
        ("the gym is down the hall on your left", "left"),
        ("on the right past the lobby is the lab", "right"),
        ("the kitchen is up ahead on the right", "right"),
        ("straight ahead is the lobby", "ahead"),
    ],
)
def test_direction_modifiers_are_kept(text: str, side: str) -> None:
    (clause,) = parse(text).clauses
    assert clause.side == side
    assert parse(text).to_json()["clauses"][0]["side"] == side


def test_pointing_names_a_place_near_the_guide_not_yet_seen() -> None:
    (clause,) = parse("on your left you can see the copy room").clauses
    assert clause == Clause(
        "allocentric", "copy room", "copy room", "near", "here", "here", True, "left", True
    )


def test_a_transcript_without_punctuation_or_case() -> None:
    result = parse("okay so um this is the kitchen the gym is down the hall")
    assert [(c.kind, c.figure) for c in result.clauses] == [
        ("egocentric", "kitchen"),
        ("allocentric", "gym"),
    ]


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("is this the kitchen", "a question"),
        ("where is the lab", "a question"),
        ("this is great", "not a place name"),
        ("on your left", "only a direction"),
        ("come this way", "imperative"),
    ],
)
def test_questions_and_chit_chat_are_refused(text: str, reason: str) -> None:
    result = parse(text)
    assert not result.understood and reason in (result.reason or "")


@pytest.mark.parametrize(
    "text",
    [
        "here we are in the server room welcome",
        "here we are in the server room, welcome",
        "here we are in the server room welcome everyone",
        "this is the server room thanks",
    ],
)
def test_a_trailing_greeting_does_not_rename_the_place(text: str) -> None:
    # transcripts have no comma before "welcome"; typed text often does
    (clause,) = parse(text).clauses
    assert (clause.kind, clause.figure) == ("egocentric", "server room")


@pytest.mark.parametrize(
    "text",
    [
        "the lab is further than the gym",
        "the lab is farther than the gym",
        "the lab is a little further than the gym",
        "the lab is just further than the gym",
    ],
)
def test_a_modifier_that_begins_a_relation_is_read_as_the_relation(text: str) -> None:
    # "further" is a modifier ("further down the hall") and begins "further than" (beyond)
    (clause,) = parse(text).clauses
    assert (clause.figure, clause.relation, clause.landmark) == ("lab", "beyond", "gym")
