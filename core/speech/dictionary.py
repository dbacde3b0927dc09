"""The domain decoder's pronouncing dictionary: only the words its language model can say.

pocketsphinx builds an n-gram search over its decoder's whole dictionary (each word mapped
to the model's, the search tree made of those it has): with the wheel's cmudict, about 135k
entries, that took ~0.65 s for every domain model, with only the model's few hundred words
under a millisecond, for the same tree. So the domain decoder starts with no words and
``DomainWords.hold`` gives it, before each model, the pronunciations the model needs: every
pronunciation of each of its words ("robot", "robot(2)": the file's entries, in its order)
and each compound place ("robot_garage") as its parts' first pronunciations in turn (what
the full dictionary's ``lookup_word`` gives).

The entries are looked up in the wheel's file itself, read once per process as lines: it is
sorted by word, each word's alternates right after it (``test_dictionary`` checks the
whole file), so a word is found by bisection instead of parsing 135k lines into a table.
"""

from __future__ import annotations

import tempfile
from bisect import bisect_left
from collections.abc import Iterable
from functools import cache
from pathlib import Path

import pocketsphinx

from core.speech.language_model import COMPOUND

# the file every decoder here loads unless told otherwise (pocketsphinx's default config)
DICTIONARY = Path(pocketsphinx.get_model_path("en-us/cmudict-en-us.dict"))

Entry = tuple[str, str]  # ("robot(2)", "R OW B AH T")


@cache
def lines() -> list[str]:
    """The wheel's dictionary file, a line an entry ("robot(2) R OW B AH T")."""
    return DICTIONARY.read_text(encoding="utf-8").splitlines()


def word_of(line: str) -> str:
    """The word an entry pronounces ("robot" for "robot(2) ...")."""
    return line.split(" ", 1)[0].split("(")[0]


@cache
def entries(word: str) -> tuple[Entry, ...]:
    """``word``'s entries (name, phones) in the file's order, its own first; () if none."""
    found, listed = [], lines()
    for index in range(rank(word), len(listed)):
        name, _, pronounced = listed[index].partition(" ")
        if name.split("(")[0] != word:
            break
        found.append((name, pronounced))
    return tuple(found)


def rank(word: str) -> int:
    """Where ``word``'s entries are (or would be) in the file."""
    return bisect_left(lines(), word, key=word_of)


def known(word: str) -> bool:
    """The wheel's dictionary has ``word``."""
    return bool(entries(word))


def phones(word: str) -> str | None:
    """``word``'s first pronunciation (a compound's: its parts' in turn), None if a word or
    part is not in the dictionary."""
    parts = [entries(part) for part in word.split(COMPOUND)]
    if not all(parts):
        return None
    return " ".join(found[0][1] for found in parts)


class DomainWords:
    """The entries one decoder holds; it adds the missing ones a model needs."""

    def __init__(self, decoder: pocketsphinx.Decoder) -> None:
        self.decoder = decoder
        self.words: set[str] = set()  # of the dictionary
        self.compounds: list[str] = []  # in the order they were added

    def hold(self, words: Iterable[str]) -> None:
        """Give the decoder every pronunciation of ``words`` it lacks. Its dictionary words
        come in the file's order (the dictionary reloaded when there are new ones), then
        the compounds in the order they came (each model's sorted), as in a decoder that
        loaded the whole file and had the compounds added: the same search, tie for tie.
        The searches are not rebuilt: the domain model's ``add_lm`` that follows builds
        its own."""
        wanted = set(words)
        listed = {word for word in wanted - self.words if COMPOUND not in word and known(word)}
        compounds = sorted(
            word for word in wanted - set(self.compounds) if COMPOUND in word and phones(word)
        )
        self.compounds += compounds
        if listed:  # reloaded: the compounds follow it again
            self.words |= listed
            held = [entry for word in sorted(self.words, key=rank) for entry in entries(word)]
            with tempfile.TemporaryDirectory() as folder:
                path = Path(folder) / "domain.dict"
                path.write_text("".join(f"{name} {pronounced}\n" for name, pronounced in held))
                self.decoder.load_dict(str(path))
            compounds = self.compounds
        for word in compounds:
            self.decoder.add_word(word, phones(word) or "", update=False)
