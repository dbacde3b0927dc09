"""The SDC parser: every supported form, refusals with reasons, and the sample tours' text."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from core.language.lexicon import canonical_label, label_type
from core.language.parser import Clause, parse
from core.speech.paraphrases import paraphrase_set

SOURCES = Path(__file__).resolve().parents[2] / "sample_tours" / "sources"


def ego(label: str, kind: str | None = None) -> Clause:
    return Clause("egocentric", label, kind or label, None, None, None)


def allo(
    figure: str, relation: str, landmark: str, hint: bool = False, figure_type: str | None = None
) -> Clause:
    return Clause("allocentric", figure, figure_type or figure, relation, landmark, landmark, hint)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("This is the gym", [ego("gym")]),
        ("THIS IS THE GYM!!", [ego("gym")]),
        ("this's the kitchen", [ego("kitchen")]),
        ("Here is the mail room", [ego("mail room")]),
        ("here's the lounge.", [ego("lounge")]),
        ("We are in the elevator lobby", [ego("elevator lobby")]),
        ("we're in the conference room", [ego("conference room")]),
        ("We are at the entrance", [ego("entrance")]),
        ("We are back in the hallway", [ego("hallway")]),
        ("Welcome to the amphitheater", [ego("amphitheater")]),
        ("Welcome back to the elevator lobby", [ego("elevator lobby")]),
        ("You are in the lab", [ego("lab")]),
        ("We are in the gym again", [ego("gym")]),
        ("This is Carrie's office", [ego("carrie's office", "office")]),
        ("Okay so, um, this is the kitchen", [ego("kitchen")]),
        ("uh and now we are in the foyer", [ego("lobby")]),
        ("Alright, this is the meeting room", [ego("conference room")]),
        (
            "This is the hallway by the stairs",
            [Clause("egocentric", "hallway", "hallway", "near", "stairs", "stairs")],
        ),
        ("The gym is down the hall", [allo("gym", "down", "hallway")]),
        ("The lab is across the lobby", [allo("lab", "across", "lobby")]),
        ("The kitchen is located through the cafeteria", [allo("kitchen", "through", "cafeteria")]),
        (
            "The elevator lobby is at the far end of the hallway",
            [allo("elevator lobby", "at the end of", "hallway")],
        ),
        ("the mail room's down the hall", [allo("mail room", "down", "hallway")]),
        (
            "The conference room is right next to the kitchen",
            [allo("conference room", "next to", "kitchen")],
        ),
        ("The restroom is beside the elevators", [allo("restroom", "next to", "elevator")]),
        ("The lounge is by the stairs", [allo("lounge", "near", "stairs")]),
        ("The gym is away from the lobby", [allo("gym", "away from", "lobby")]),
        ("The lab is beyond the kitchen", [allo("lab", "beyond", "kitchen")]),
        ("The office is past the kitchen", [allo("office", "past", "kitchen")]),
        (
            "The conference room is next to Carrie's office",
            [
                Clause(
                    "allocentric",
                    "conference room",
                    "conference room",
                    "next to",
                    "carrie's office",
                    "office",
                )
            ],
        ),
        ("Down the hall is the gym", [allo("gym", "down", "hallway")]),
        ("Past the kitchen is the dining room", [allo("dining room", "past", "kitchen")]),
        (
            "There is a lounge next to the conference room",
            [allo("lounge", "next to", "conference room", hint=True)],
        ),
        ("There's a kitchen down the hall", [allo("kitchen", "down", "hallway", hint=True)]),
        ("Near the kitchen there is a lounge", [allo("lounge", "near", "kitchen", hint=True)]),
        (
            "This is the kitchen and the gym is down the hall",
            [ego("kitchen"), allo("gym", "down", "hallway")],
        ),
        (
            "This is the lobby. Then the lab is across the lobby",
            [ego("lobby"), allo("lab", "across", "lobby")],
        ),
        (
            "This is the kitchen, the gym is down the hall",
            [ego("kitchen"), allo("gym", "down", "hallway")],
        ),
        (
            "The lab is across the lobby and down the hall",
            [allo("lab", "across", "lobby"), allo("lab", "down", "hallway")],
        ),
        ("Right next to the kitchen is the lounge", [allo("lounge", "next to", "kitchen")]),
        (
            "The gym is down the hallway where you can see the pool",
            [allo("gym", "down", "hallway")],
        ),
        (
            "Opposite the whiteboard on the right is the lab",
            [replace(allo("lab", "across", "whiteboard"), side="right")],
        ),
        (
            "This is the lobby -- the lab is across the lobby",
            [ego("lobby"), allo("lab", "across", "lobby")],
        ),
        (
            "The blorp room is down the zorg wing",
            [Clause("allocentric", "blorp room", "room", "down", "zorg wing", "zorg wing")],
        ),
    ],
)
def test_forms(text: str, expected: list[Clause]) -> None:
    result = parse(text)
    assert result.understood, result.reason
    assert result.reason is None
    assert list(result.clauses) == expected


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("", "empty utterance"),
        ("   \n\t", "empty utterance"),
        ("um, okay", "only fillers"),
        ("turn left at the next door", "imperative"),
        ("walk through the door", "imperative"),
        ("what a nice day", "not a place description"),
        ("asdf qwer", "not a place description"),
        ("The gym is down", "the relation 'down' has no landmark"),
        ("The gym is next to the", "the relation 'next to' has no landmark"),
        ("the gym is in the basement", "no supported spatial relation"),
        ("the gym is big", "no supported spatial relation"),
        ("it is down the hall", "pronoun"),
        ("there is a kitchen", "'there is' without a relation"),
        ("this is next to the kitchen", "says where this place is"),
        ("we are near the kitchen", "'in' or 'at'"),
        ("This is the kitchen and turn left", "cannot read 'turn left'"),
        ("Just past it on the left is the lab", "the landmark 'it' is a pronoun"),
        ("past the elevators bathrooms are just past the fountains", "starts with a relation"),
    ],
)
def test_not_understood_with_reason(text: str, reason: str) -> None:
    result = parse(text)
    assert not result.understood
    assert result.clauses == ()
    assert reason in result.reason


def test_to_json_payload() -> None:
    payload = parse("The gym is down the hall").to_json()
    assert payload["understood"] is True and payload["reason"] is None
    clause = payload["clauses"][0]
    assert {
        k: clause[k]
        for k in ("kind", "figure", "relation", "landmark", "figure_type", "landmark_type")
    } == {
        "kind": "allocentric",
        "figure": "gym",
        "relation": "down",
        "landmark": "hallway",
        "figure_type": "gym",
        "landmark_type": "hallway",
    }
    assert json.loads(json.dumps(payload)) == payload


def test_results_say_whether_understood_and_why_not() -> None:
    possessive = parse("This is Carrie's office")
    assert possessive.understood and possessive.reason is None
    assert possessive.to_json()["clauses"][0]["figure_type"] == "office"
    imperative = parse("turn left")
    assert not imperative.understood and imperative.clauses == ()
    assert imperative.reason == (
        "cannot read 'turn left': an instruction (imperative), not a description of a place"
    )


def _region_labels(world: dict) -> dict[str, str]:
    labels = {region["id"]: region["label"] for region in world.get("regions") or []}
    labels.update({rid: r["label"] for rid, r in (world.get("tagged_regions") or {}).items()})
    return labels


def _same_place(parsed: str, region_label: str) -> bool:
    return canonical_label(parsed) == canonical_label(region_label) or label_type(
        parsed
    ) == label_type(region_label)


def _narration_entries() -> list[tuple[str, dict, dict[str, str]]]:
    cases = []
    for path in sorted(SOURCES.glob("*/narration*.json")):
        world_path = path.parent / "world.json"
        labels = _region_labels(json.loads(world_path.read_text())) if world_path.exists() else {}
        for entry in json.loads(path.read_text())["entries"]:
            cases.append((entry["text"], entry.get("meaning") or {}, labels))
    return cases


def test_every_sample_tour_utterance_parses_to_its_meaning() -> None:
    cases = _narration_entries()
    assert len(cases) > 80
    for text, meaning, labels in cases:
        result = parse(text)
        assert result.understood, (text, result.reason)
        assert len(result.clauses) == 1, text
        clause = result.clauses[0]
        if not meaning:
            assert clause.kind == "egocentric", text
            continue
        assert clause.kind == meaning["kind"], text
        assert _same_place(clause.figure, labels[meaning["figure_region"]]), text
        if clause.kind == "allocentric":
            assert clause.relation == meaning["relation"], text
            assert _same_place(clause.landmark, labels[meaning["landmark_region"]]), text


def test_paraphrases_are_new_phrasings() -> None:
    sample_texts = {text.lower() for text, _, _ in _narration_entries()}
    assert not sample_texts & {p.text.lower() for p in paraphrase_set()}
