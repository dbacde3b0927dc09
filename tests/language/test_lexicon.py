"""Label and relation canonicalization: synonyms, open vocabulary, type/name split."""

from __future__ import annotations

import pytest

from core.language.lexicon import RELATIONS, canonical_label, canonical_relation, label_type, tokens


@pytest.mark.parametrize(
    ("phrase", "label"),
    [
        ("The Hall", "hallway"),
        ("a corridor", "hallway"),
        ("hallway", "hallway"),
        ("the foyer", "lobby"),
        ("the elevator area", "elevator lobby"),
        ("Elevator Lobby", "elevator lobby"),
        ("the meeting room", "conference room"),
        ("bathroom", "restroom"),
        ("the canteen", "cafeteria"),
        ("cafe", "cafeteria"),
        ("the laboratory", "lab"),
        ("kitchenette", "kitchen"),
        ("the front door", "entrance"),
        ("entryway", "entrance"),
        ("the court", "courtyard"),
        ("auditorium", "amphitheater"),
        ("the gymnasium", "gym"),
        ("mailroom", "mail room"),
        ("the Mail Room", "mail room"),
        ("um the lounge again", "lounge"),
        ("Carrie\u2019s laboratory", "carrie's lab"),
    ],
)
def test_synonyms_map_to_one_label(phrase: str, label: str) -> None:
    assert canonical_label(phrase) == label


@pytest.mark.parametrize(
    ("phrase", "label"),
    [
        ("the lecture hall", "lecture hall"),
        ("Killian Court", "killian court"),
        ("the infinite corridor", "infinite corridor"),
        ("the blue widget room", "blue widget room"),
        ("room 32-D808", "room 32-d808"),
        ("the", ""),
    ],
)
def test_unknown_phrases_are_their_own_label(phrase: str, label: str) -> None:
    assert canonical_label(phrase) == label


@pytest.mark.parametrize(
    ("label", "kind"),
    [
        ("carrie's office", "office"),
        ("Carrie's laboratory", "lab"),
        ("32-d808 office", "office"),
        ("gym", "gym"),
        ("elevator lobby", "elevator lobby"),
        ("the lobby", "lobby"),
        ("hallway by the stairs", "hallway"),
        ("infinite corridor", "hallway"),
        ("lecture hall", "lecture hall"),
        ("dining room", "dining room"),
        ("blue widget", "blue widget"),
    ],
)
def test_type_of_a_label(label: str, kind: str) -> None:
    assert label_type(label) == kind


@pytest.mark.parametrize(
    ("phrase", "relation"),
    [
        ("down", "down"),
        ("down from", "down"),
        ("down the", "down"),
        ("up the", "down"),
        ("through", "through"),
        ("is located through", "through"),
        ("near", "near"),
        ("by", "near"),
        ("close to", "near"),
        ("across", "across"),
        ("across from", "across"),
        ("on the other side of", "across"),
        ("past", "past"),
        ("just past", "past"),
        ("beyond", "beyond"),
        ("behind", "beyond"),
        ("next to", "next to"),
        ("right next to", "next to"),
        ("beside", "next to"),
        ("away from", "away from"),
        ("at the end of", "at the end of"),
        ("at the far end of", "at the end of"),
        ("is located right next to", "next to"),
        ("Next To", "next to"),
    ],
)
def test_relation_variants(phrase: str, relation: str) -> None:
    assert canonical_relation(phrase) == relation
    assert relation in RELATIONS


@pytest.mark.parametrize(
    "phrase", ["into", "on your left", "with your back to", "towards", "in", "", "turn left"]
)
def test_unsupported_relations_are_none(phrase: str) -> None:
    assert canonical_relation(phrase) is None


def test_tokens_keep_possessives_and_room_numbers() -> None:
    assert tokens("Carrie\u2019s office, 32-D808!") == ["carrie's", "office", "32-d808"]
