"""Utterances cut into clause-sized segments of normalized tokens, the parser's input.

A segment ends at sentence punctuation, commas, dashes and brackets, and at "and" and
"then". Contractions are expanded ("here's", "we're", "the mail room's down the hall");
"Carrie's office" stays a possessive because no relation follows it. Disfluencies ("um")
are dropped anywhere, fillers ("ok", "all right") at the start of a segment, and segments
left empty are dropped.
"""

from __future__ import annotations

import re

from core.language.lexicon import FILLERS, RELATION_MODIFIERS, match_relation, tokens

_CONTRACTIONS = {
    "this's": ["this", "is"],
    "here's": ["here", "is"],
    "there's": ["there", "is"],
    "that's": ["that", "is"],
    "it's": ["it", "is"],
    "we're": ["we", "are"],
    "you're": ["you", "are"],
    "they're": ["they", "are"],
}
_DISFLUENCIES = frozenset({"um", "uh", "uhm", "er", "erm"})
_SEGMENT_BREAK = re.compile(r"[.!?;,:()\"]+|\n|--+|\s-\s")


def split_segments(text: str) -> list[list[str]]:
    """Normalized token lists, one per clause-sized piece; pieces of only fillers dropped."""
    segments = []
    for piece in _SEGMENT_BREAK.split(text):
        current: list[str] = []
        for word in _expand(tokens(piece)):
            if word in ("and", "then"):
                segments.append(current)
                current = []
            elif word not in _DISFLUENCIES:
                current.append(word)
        segments.append(current)
    return [words for words in map(_strip_fillers, segments) if words]


def starts_relation(words: list[str], index: int) -> bool:
    """Whether a supported relation (after optional modifiers) starts at ``words[index]``."""
    while index < len(words) and words[index] in RELATION_MODIFIERS:
        index += 1
    return index < len(words) and match_relation(words, index) is not None


def _expand(words: list[str]) -> list[str]:
    out: list[str] = []
    for index, word in enumerate(words):
        if word in _CONTRACTIONS:
            out += _CONTRACTIONS[word]
        elif word.endswith("'s") and starts_relation(words, index + 1):
            out += [word[:-2], "is"]
        else:
            out.append(word)
    return out


def _strip_fillers(words: list[str]) -> list[str]:
    while words:
        if words[:2] == ["all", "right"]:
            words = words[2:]
        elif words[0] in FILLERS:
            words = words[1:]
        else:
            break
    return words
