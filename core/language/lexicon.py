"""The words the parser knows: place labels, their types, and spatial relations.

The label vocabulary is open: a phrase that is not in the synonym table is its own label
(lower case, articles and fillers stripped). Only *whole* phrases are mapped by the table,
so "lecture hall" stays "lecture hall" while "hall" becomes "hallway".

Relations are closed: ``canonical_relation`` maps a surface phrase to one of
``RELATIONS`` or returns None. Choices worth knowing:

* "up" (the hall) means the same as "down" (the hall): along it, away from the speaker.
* "by", "close to", "not far from" map to "near"; "beside", "adjacent to" to "next to".
* "behind" maps to "beyond" (on the far side of the landmark as seen from the robot).
* "after" maps to "past"; "opposite (from)", "on the other side of" to "across".
* "to the end of", "at the far/other end of" map to "at the end of".
"""

from __future__ import annotations

import re

RELATIONS = (
    "down",
    "through",
    "near",
    "across",
    "past",
    "beyond",
    "next to",
    "away from",
    "at the end of",
)

ARTICLES = frozenset({"the", "a", "an", "our", "some"})
FILLERS = frozenset(
    "okay ok so um uh uhm er erm hmm mm ah and now then alright well oh hey also yeah right "
    "everyone everybody folks guys".split()
)
PRONOUNS = frozenset(
    "it this that these those here there they them you we us me one where what which".split()
)
IMPERATIVES = frozenset(
    "turn go walk take head continue follow enter exit pass make keep proceed cross bear face "
    "leave stop move drive look veer get come let lets please wait hold check watch notice "
    "remember try mind stay orient start".split()
)
QUESTION_STARTS = frozenset(
    "is are am do does did can could would will should shall may might have has".split()
)
WH_WORDS = frozenset("what where which who whom whose why how when".split())

_SYNONYMS = {
    "hallway": ("hall", "hallway", "corridor", "hallways", "halls", "corridors"),
    "lobby": ("lobby", "foyer"),
    "elevator lobby": (
        "elevator lobby",
        "elevator area",
        "elevators lobby",
        "elevator bank",
        "elevator hall",
        "elevator lobby area",
    ),
    "conference room": ("conference room", "meeting room", "conference area"),
    "restroom": (
        "restroom",
        "bathroom",
        "washroom",
        "toilet",
        "toilets",
        "restrooms",
        "bathrooms",
        "men's room",
        "women's room",
    ),
    "cafeteria": ("cafeteria", "cafe", "caf\u00e9", "canteen"),
    "lab": ("lab", "laboratory"),
    "kitchen": ("kitchen", "kitchenette"),
    "office": ("office",),
    "entrance": ("entrance", "entryway", "entry", "front door", "main entrance"),
    "courtyard": ("courtyard", "court"),
    "amphitheater": ("amphitheater", "amphitheatre", "auditorium"),
    "gym": ("gym", "gymnasium"),
    "lounge": ("lounge", "lounge area", "break room"),
    "mail room": ("mail room", "mailroom"),
    "stairs": ("stairs", "staircase", "stairwell", "stairway"),
    "elevator": ("elevator", "elevators"),
}
_CANONICAL = {variant: label for label, variants in _SYNONYMS.items() for variant in variants}
SYNONYM_PHRASES = frozenset(_CANONICAL)
"""Every phrase the synonym table maps ("corridor", "men's room"), for the speech model."""

# Type words beyond the synonym table: a label ending in one of these has it as its type.
_EXTRA_TYPES = (
    "lecture hall",
    "classroom",
    "library",
    "atrium",
    "dining room",
    "copy room",
    "printer room",
    "server room",
    "storage room",
    "reception",
    "study area",
    "workshop",
    "room",
    "door",
    "exit",
    "intersection",
    "cubicle",
    "bridge",
)
TYPE_WORDS = frozenset(_SYNONYMS) | frozenset(_EXTRA_TYPES)

_RELATION_VARIANTS = {
    "down": ("down", "down from", "up", "further down", "farther down", "along", "up from"),
    "through": ("through", "thru", "through from", "via", "straight through"),
    "near": ("near", "near to", "nearby", "by", "close to", "close by", "not far from"),
    "across": (
        "across",
        "across from",
        "on the other side of",
        "opposite",
        "opposite from",
        "opposite of",
        "across the way from",
        "on the opposite side of",
    ),
    "past": ("past", "after", "just past", "beyond the end of"),
    "beyond": ("beyond", "behind", "further than", "farther than"),
    "next to": (
        "next to",
        "beside",
        "besides",
        "adjacent to",
        "alongside",
        "to the side of",
        "right beside",
        "on the side of",
    ),
    "away from": ("away from", "far from", "far away from"),
    "at the end of": (
        "at the end of",
        "at the far end of",
        "at the other end of",
        "the end of",
        "end of",
        "to the end of",
        "at the very end of",
        "on the end of",
        "the far end of",
        "down at the end of",
        "up at the end of",
        "down at the far end of",
    ),
}
RELATION_PHRASES: tuple[tuple[tuple[str, ...], str], ...] = tuple(
    sorted(
        (
            (tuple(variant.split()), relation)
            for relation, variants in _RELATION_VARIANTS.items()
            for variant in variants
        ),
        key=lambda entry: -len(entry[0]),
    )
)
"""(tokens, canonical relation), longest first, so "next to" wins over a shorter match."""

# Words that may stand between the copula and the relation: "is located right next to".
RELATION_MODIFIERS = frozenset(
    "is are located situated found just right directly straight also actually immediately "
    "way further farther".split()
)
MODIFIER_PHRASES = (("all", "the", "way"), ("a", "little", "bit"), ("a", "little"), ("a", "bit"))
"""Several-word modifiers ("all the way down the hall", "a little past the lab")."""
_TRAILING = frozenset(
    "again here there now today everyone everybody folks guys over right from "
    "welcome thanks".split()
)
_WORD = re.compile(r"[a-z0-9\u00e9]+(?:['-][a-z0-9\u00e9]+)*")


def tokens(text: str) -> list[str]:
    """Lower-case word tokens; apostrophes and hyphens inside words are kept ("carrie's")."""
    text = text.lower().replace("\u2019", "'").replace("\u2018", "'")
    return _WORD.findall(text)


def canonical_label(phrase: str) -> str:
    """The label a phrase names: "The Hall" -> "hallway", "Carrie's laboratory" -> "carrie's lab".

    Leading articles and fillers and trailing words that do not name ("again", "over here",
    "everyone") are dropped; unknown phrases are returned as their cleaned-up text (open
    vocabulary). Empty when nothing is left.
    """
    words = tokens(phrase)
    while words and (words[0] in ARTICLES or words[0] in FILLERS):
        words = words[1:]
    while words and words[-1] in _TRAILING:
        words = words[:-1]
    text = " ".join(words)
    if text in _CANONICAL:
        return _CANONICAL[text]
    possessive = re.fullmatch(r"(\S+'s?) (.+)", text)
    if possessive and possessive.group(2) in _CANONICAL:
        return f"{possessive.group(1)} {_CANONICAL[possessive.group(2)]}"
    return text


def label_type(label: str) -> str:
    """The type of place a label names: "carrie's office" -> "office", "gym" -> "gym".

    The head noun phrase (the part before a relation, as in "hallway by the stairs") is
    matched against the known type words, longest suffix first ("elevator lobby" before
    "lobby"); a label with no known type word is its own type.
    """
    words = canonical_label(label).split()
    head = words[: _first_relation_index(words)] or words
    for start in range(len(head)):
        suffix = " ".join(head[start:])
        suffix = _CANONICAL.get(suffix, suffix)
        if suffix in TYPE_WORDS:
            return suffix
    return " ".join(words)


def canonical_relation(phrase: str) -> str | None:
    """The canonical relation a phrase expresses ("is located right next to" -> "next to").

    Copulas and modifiers in front and articles at the end are ignored; None when the
    phrase is not one of the supported relations (e.g. "into", "on your left").
    """
    words = tokens(phrase)
    while words and words[0] in RELATION_MODIFIERS:
        words = words[1:]
    while words and words[-1] in ARTICLES:
        words = words[:-1]
    for variant, relation in RELATION_PHRASES:
        if tuple(words) == variant:
            return relation
    return None


def match_relation(words: list[str], start: int) -> tuple[str, int] | None:
    """The longest relation phrase at ``words[start:]``: (canonical relation, its length)."""
    for variant, relation in RELATION_PHRASES:
        if tuple(words[start : start + len(variant)]) == variant:
            return relation, len(variant)
    return None


def skip_modifiers(words: list[str], index: int) -> int:
    """The index after the relation modifiers ("is just", "all the way") at ``words[index:]``.
    When no relation follows them, a modifier that begins one is kept: "further than" is
    "beyond", while "further down from" is "further" before "down from"."""
    start, index = index, _after_modifiers(words, index)
    if match_relation(words, index) is None:
        return next((k for k in range(start, index) if match_relation(words, k)), index)
    return index


def _after_modifiers(words: list[str], index: int) -> int:
    while index < len(words):
        if words[index] in RELATION_MODIFIERS:
            index += 1
            continue
        phrase = next(
            (p for p in MODIFIER_PHRASES if tuple(words[index : index + len(p)]) == p), ()
        )
        if not phrase:
            return index
        index += len(phrase)
    return index


def _first_relation_index(words: list[str]) -> int:
    for index in range(1, len(words)):
        if match_relation(words, index):
            return index
    return len(words)
