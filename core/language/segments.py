"""Utterances cut into clause-sized segments of normalized tokens, the parser's input.

Typed and transcribed speech alike: case and punctuation are optional. A segment ends at
sentence punctuation, commas, dashes and brackets, and at "and" and "then"; a comma after a
word that cannot end a phrase ("this is the kitchen near the, big window") does not end it.
Contractions are expanded ("here's", "we've", "the mail room's down the hall"); "Carrie's
office" stays a possessive because no relation follows it. Then the way people talk is
undone, in this order: disfluencies ("um") and hedges ("you know", "kind of") go anywhere;
a repair replaces what it corrects ("the lobby, I mean the kitchen", "the kit- the kitchen",
or a whole restart "the gym is past, sorry, the gym is down the hall"); repetitions collapse
("this is is the the kitchen"); fillers go at the start; and the many presentative forms are
rewritten to the few the parser reads ("here we are in" -> "we are in", "this would be" ->
"this is", "you can see" -> "you see"). Segments left empty or only greetings are dropped.
"""

from __future__ import annotations

import re

from core.language.lexicon import (
    ARTICLES,
    FILLERS,
    match_relation,
    skip_modifiers,
    tokens,
)


def _phrases(text: str) -> tuple[tuple[str, ...], ...]:
    return tuple(tuple(phrase.split()) for phrase in text.split("|"))


_CONTRACTIONS = dict(
    pair.split("=")
    for pair in (
        "this's=this is|here's=here is|there's=there is|that's=that is|it's=it is|we're=we are|"
        "you're=you are|they're=they are|we've=we have|you've=you have|you'll=you will|"
        "we'll=we will|i'm=i am|let's=let us|what's=what is|where's=where is|who's=who is|"
        "how's=how is|there're=there are|here're=here are"
    ).split("|")
)
DISFLUENCIES = frozenset("um uh uhm er erm hmm mm ah eh".split())
_HEDGES = _phrases("you know|i guess|i think|i believe|kind of|sort of|basically|like|at last")
_EDIT_TERMS = _phrases("i mean|i meant|sorry|or rather|rather|no wait|no sorry|wait|correction")
_EDIT_TERMS += _phrases("scratch that")
_COPULAS = frozenset({"is", "are"})
_GREETINGS = set(
    _phrases(
        "here we are|here we go|welcome|welcome everyone|welcome everybody|welcome back|"
        "as you can see|thank you|thanks|everyone|everybody|folks|guys|let me see|let us see|"
        "here|over here|i mean|sorry|excuse me|good|great|perfect"
    )
)
REWRITES = {
    tuple(surface.split()): tuple(canonical.split())
    for line in (
        "here we are in=we are in|here we are at=we are at|here we are inside=we are in|"
        "here we are=this is|this here is=this is|this right here is=this is|"
        "over here is=here is|over here we have=here is|here we have=here is|"
        "here you have=here is|here you can see=here is|this would be=this is|"
        "this will be=this is|this is going to be=this is|this is gonna be=this is|"
        "this is called=this is|"
        "this is known as=this is|this is what we call=this is|this room is called=this is|"
        "this place is called=this is|we call this=this is|they call this=this is|"
        "we have arrived at=we are at|we have arrived in=we are in|we arrived at=we are at|"
        "we have reached=we are at|we reached=we are at|we have come to=we are at|"
        "we have made it to=we are at|we made it to=we are at|we are standing in=we are in|"
        "we are now standing in=we are in|we are standing at=we are at|"
        "we are walking into=we are in|we are walking through=we are in|"
        "we have entered=we are in|we just entered=we are in|entering=we are in|"
        "now entering=we are in|you are looking at=you see|you can see=you see|"
        "you will see=you see|you can find=you see|you will find=you see|"
        "you will notice=you see|you may notice=you see|there you can see=you see|"
        "we have=you see|if you look=|if you look over=|take a look=|you should see=you see"
    ).split("|")
    for surface, canonical in [line.split("=")]
}
_REWRITE_ORDER = sorted(REWRITES, key=len, reverse=True)
_SEEING = [s for s in _REWRITE_ORDER if REWRITES[s] == ("you", "see") and s[0] == "you"]
SIDES: dict[tuple[str, ...], str | None] = {
    (prep, *det, direction, *tail): direction
    for prep in ("on", "to")
    for det in ((), ("the",), ("your",), ("my",), ("our",))
    for direction in ("left", "right")
    for tail in ((), ("hand",), ("hand", "side"), ("side",))
}
SIDES |= {
    tuple(p.split()): "ahead"
    for p in "up ahead|straight ahead|right ahead|just ahead|ahead of us|ahead".split("|")
}
SIDES |= {tuple(p.split()): None for p in ("over there", "right there", "out there")}
# only at the start: "the door in front of you" is a landmark, "in front of us is X" points
_LEADING_SIDES = {tuple(p.split()): "ahead" for p in ("in front of us", "in front of you")}
_SIDE_ORDER = sorted(SIDES, key=len, reverse=True)
_DANGLING = (
    ARTICLES | _COPULAS | frozenset("of to this at in on from near by past next just".split())
)
_TRUNCATED = re.compile(r"(?<=[A-Za-z])-(?=\s|$)")
_HARD_BREAK = re.compile(r"[.!?]+(?:\s|$)|\n")
_SOFT_BREAK = re.compile(r"[;,:()\"]+|--+|\s-\s")


def split_segments(text: str) -> list[list[str]]:
    """Normalized token lists, one per clause-sized piece; pieces of only fillers dropped."""
    text = _TRUNCATED.sub(" i mean ", text)
    segments: list[list[str]] = []
    for sentence in _HARD_BREAK.split(text):
        for piece in _joined_pieces(sentence):
            current: list[str] = []
            for word in piece:
                if word in ("and", "then"):
                    segments.append(current)
                    current = []
                else:
                    current.append(word)
            segments.append(current)
    normalized = (_normalize(words) for words in segments)
    return [words for words in normalized if words and tuple(words) not in _GREETINGS]


def starts_relation(words: list[str], index: int) -> bool:
    """Whether a supported relation (after optional modifiers) starts at ``words[index]``."""
    index = skip_modifiers(words, index)
    return index < len(words) and match_relation(words, index) is not None


def _joined_pieces(sentence: str) -> list[list[str]]:
    """Token lists between soft breaks, a piece ending in a dangling word joined to the next."""
    pieces: list[list[str]] = []
    for piece in _SOFT_BREAK.split(sentence):
        words = [word for word in _expand(tokens(piece)) if word not in DISFLUENCIES]
        if not words:
            continue
        if pieces and _continues(pieces[-1], words):
            pieces[-1] = pieces[-1] + words
        else:
            pieces.append(words)
    return pieces


def take_side(words: list[str]) -> tuple[list[str], str | None, bool]:
    """The words without their first side phrase, the side ("left", "right", "ahead",
    "behind", or None) and whether a side phrase or "over there" pointed somewhere."""
    for index in range(len(words)):
        phrase = next((p for p in _SIDE_ORDER if tuple(words[index : index + len(p)]) == p), None)
        if phrase is not None and words[index + len(phrase) : index + len(phrase) + 1] != ["of"]:
            return words[:index] + words[index + len(phrase) :], SIDES[phrase], True
    return words, None, False


def _continues(before: list[str], words: list[str]) -> bool:
    """Whether a comma between two pieces is a pause inside one phrase: after a dangling
    word, around a bare side or an edit term, before a relation that has no verb."""
    return (
        before[-1] in _DANGLING
        or _is_side_only(before)
        or _is_side_only(words)
        or bool(_phrase_at(words, 0, _EDIT_TERMS))
        or any(_phrase_at(before, i, _EDIT_TERMS) for i in range(len(before) - 2, len(before)))
        or (starts_relation(words, 0) and not _COPULAS & set(words))
    )


def _is_side_only(words: list[str]) -> bool:
    rest, _, pointed = take_side(words)
    return pointed and not rest


def _sides_last(words: list[str]) -> list[str]:
    """A leading side phrase moved to the end ("on your left is X" -> "you see X on your
    left") and "to the left of Y" read as "next to Y on the left"."""
    for index in range(len(words)):
        phrase = next((p for p in _SIDE_ORDER if tuple(words[index : index + len(p)]) == p), ())
        after = index + len(phrase)
        if phrase and SIDES[phrase] in ("left", "right") and words[after : after + 1] == ["of"]:
            side = ["on", "the", str(SIDES[phrase])]
            return words[:index] + ["next", "to"] + words[after + 1 :] + side
    lead = _phrase_at(words, 0, (*_LEADING_SIDES, *_SIDE_ORDER))
    if not lead or len(words) == len(lead):
        return words
    side, rest = (list(lead) if lead in SIDES else ["up", "ahead"]), words[len(lead) :]
    if rest[:1] in (["is"], ["are"]):
        rest = ["you", "see"] + rest[1:]
    elif rest[:2] in (["there", "is"], ["there", "are"]):
        rest = ["you", "see"] + rest[2:]
    return rest + side


def _expand(words: list[str]) -> list[str]:
    out: list[str] = []
    for index, word in enumerate(words):
        if word in _CONTRACTIONS:
            out += _CONTRACTIONS[word].split()
        elif word.endswith("'s") and starts_relation(words, index + 1):
            out += [word[:-2], "is"]
        else:
            out.append(word)
    return out


def _normalize(words: list[str]) -> list[str]:
    words = _drop_hedges(words)
    words = _collapse_repeats(_repair(words))
    return _you_see(_rewrite(_sides_last(_strip_fillers(words))))


def _you_see(words: list[str]) -> list[str]:
    """ "you will see", "you can find" ... anywhere read as "you see"."""
    for index in range(1, len(words)):
        surface = next((s for s in _SEEING if tuple(words[index : index + len(s)]) == s), None)
        if surface is not None:
            return words[:index] + ["you", "see"] + words[index + len(surface) :]
    return words


def _drop_hedges(words: list[str]) -> list[str]:
    out: list[str] = []
    index = 0
    while index < len(words):
        hedge = _phrase_at(words, index, _HEDGES)
        follows = words[index + len(hedge) : index + len(hedge) + 1]
        if hedge == ("like",) and not (follows and _opens_phrase(words, index + 1)):
            hedge = ()
        if hedge:
            index += len(hedge)
        else:
            out.append(words[index])
            index += 1
    return out


def _repair(words: list[str]) -> list[str]:
    """Apply each edit term: the repair after it replaces the words it corrects."""
    for index in range(len(words) - 1, -1, -1):
        term = _phrase_at(words, index, _EDIT_TERMS)
        if not term:
            continue
        before, repair = words[:index], words[index + len(term) :]
        if not repair:
            return before
        if any(word in _COPULAS for word in repair) or not before:
            return repair  # a restart: the whole clause said again
        return _repair(before[: _reparandum_start(before, repair)] + repair)
    return words


def _reparandum_start(before: list[str], repair: list[str]) -> int:
    """Where the corrected words begin: the last word the repair starts with, the last
    relation when it starts with one, else after the last article."""
    same = [i for i, word in enumerate(before) if word == repair[0]]
    if same:
        return same[-1]
    if starts_relation(repair, 0):
        relations = [i for i in range(len(before)) if match_relation(before, i)]
        if relations:
            return relations[-1]
    articles = [i for i, word in enumerate(before) if word in ARTICLES]
    return articles[-1] + 1 if articles else len(before)


def _collapse_repeats(words: list[str]) -> list[str]:
    for size in (4, 3, 2, 1):
        index = 0
        while index + 2 * size <= len(words):
            if words[index : index + size] == words[index + size : index + 2 * size]:
                words = words[: index + size] + words[index + 2 * size :]
            else:
                index += 1
    return words


def _strip_fillers(words: list[str]) -> list[str]:
    while words:
        if words[:2] == ["all", "right"]:
            words = words[2:]
        elif words[0] in FILLERS:
            words = words[1:]
        else:
            break
    return words


def _rewrite(words: list[str]) -> list[str]:
    """The presentative forms at the start rewritten to the parser's (twice: "if you look
    you will see" -> "you will see" -> "you see")."""
    for _ in range(2):
        surface = next((s for s in _REWRITE_ORDER if tuple(words[: len(s)]) == s), None)
        if surface is None:
            return words
        rest = words[len(surface) :]
        words = _strip_fillers(list(REWRITES[surface]) + rest) if rest else []
    return words


def _phrase_at(words: list[str], index: int, phrases: tuple[tuple[str, ...], ...]) -> tuple:
    return next((p for p in phrases if tuple(words[index : index + len(p)]) == p), ())


def _opens_phrase(words: list[str], index: int) -> bool:
    return words[index] in ARTICLES or words[index] == "this" or starts_relation(words, index)
