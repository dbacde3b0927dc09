"""A finite-state grammar of the guide's speech: the parser's constructions over the places
this session knows, for pocketsphinx's JSGF search beside the n-gram domain model.

It is generated at run time from the parser's and the lexicon's own phrase tables (not
from any sentence of the paraphrase set or the speech benchmark): the presentative forms
the parser rewrites ("here we are in", "over here is", "you can see"), the relation
phrases and their modifiers ("just", "all the way"), the sides ("on your left"), the
fillers and trailing words a guide adds, the existential and fronted forms ("there is a X
REL the Y", "REL the Y is the X"), the deictic landmark "here" and "this way"; the places
are the lexicon's types and synonyms and the session's vocabulary. A clause may be followed
by a second one (with or without "and"). Words the pronouncing dictionary lacks cannot be
decoded: every phrase holding one is left out.

``Grammar.rules`` is the grammar as data (rule name -> alternatives, each a tuple of words
and ``<rule>`` references; an empty alternative makes the rule optional); ``jsgf`` writes
it for ``Decoder.add_jsgf_string``; ``sample`` expands it at random (the tests check that
the parser understands what it generates).
"""

from __future__ import annotations

import random
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from core.language.lexicon import (
    ARTICLES,
    FILLERS,
    MODIFIER_PHRASES,
    RELATION_MODIFIERS,
    RELATION_PHRASES,
    SYNONYM_PHRASES,
    TYPE_WORDS,
    tokens,
)
from core.language.parser import parse
from core.language.segments import DISFLUENCIES, REWRITES, SIDES

NAME = "guide"
Alternative = tuple[str, ...]
# what the parser's rewrites turn a presentative into; the bare forms it reads itself
_PRESENTATIVE_MEANINGS = {("this", "is"), ("we", "are", "in"), ("we", "are", "at"), ("here", "is")}
_BARE_PRESENTATIVES = (*_PRESENTATIVE_MEANINGS, ("welcome", "to"), ("you", "see"))
_COPULAS = (("is",), ("are",))
_LEADING = (("okay",), ("so",), ("and",), ("now",), ("alright",), ("well",), ("right",))
_TRAILING = (("here",), ("now",), ("again",), ("everyone",), ("welcome",), ("thanks",))
_FORMS: tuple[Alternative, ...] = (
    ("<lead>", "<presentative>", "<np>", "<side>", "<trail>"),
    ("<lead>", "<np>", "<copula>", "<modifier>", "<relation>", "<landmark>", "<side>"),
    ("<lead>", "<np>", "<copula>", "this", "way"),
    ("<lead>", "<np>", "<copula>", "<sided>"),
    ("<lead>", "there", "<copula>", "<np>", "<modifier>", "<relation>", "<landmark>", "<side>"),
    ("<lead>", "there", "<copula>", "<np>", "<sided>"),
    ("<lead>", "<sided>", "there", "<copula>", "<np>"),
    ("<lead>", "<sided>", "<copula>", "<np>"),
    ("<lead>", "<modifier>", "<relation>", "<landmark>", "<copula>", "<np>"),
)


@dataclass(frozen=True)
class Grammar:
    """The rules (``<utterance>`` is the public one), the places and the words left out."""

    rules: dict[str, tuple[Alternative, ...]]
    places: tuple[str, ...]
    unknown_words: tuple[str, ...]

    def jsgf(self) -> str:
        """The grammar in JSGF, for ``pocketsphinx.Decoder.add_jsgf_string``."""
        lines = ["#JSGF V1.0;", f"grammar {NAME};"]
        for name, alternatives in self.rules.items():
            public = "public " if name == "utterance" else ""
            body = " | ".join(" ".join(a) if a else "<NULL>" for a in alternatives)
            lines.append(f"{public}<{name}> = {body};")
        return "\n".join(lines) + "\n"

    def sample(self, rng: random.Random, rule: str = "utterance") -> str:
        """One sentence of the grammar, chosen at random."""
        words: list[str] = []
        for item in rng.choice(self.rules[rule]):
            if item.startswith("<"):
                words += self.sample(rng, item[1:-1]).split()
            else:
                words.append(item)
        return " ".join(words)


def build_grammar(vocabulary: Iterable[str], known: Callable[[str], bool]) -> Grammar:
    """The grammar over the session's ``vocabulary`` (labels heard so far) and the lexicon's
    places; ``known(word)``: the pronouncing dictionary has it."""
    unknown: set[str] = set()

    def keep(phrases: Iterable[Alternative]) -> tuple[Alternative, ...]:
        kept = []
        for phrase in dict.fromkeys(phrases):
            missing = {word for word in phrase if not known(word)}
            unknown.update(missing)
            if not missing:
                kept.append(phrase)
        return tuple(kept)

    heard = [tuple(tokens(label)) for label in vocabulary]
    lexicon = sorted(tuple(tokens(p)) for p in TYPE_WORDS | SYNONYM_PHRASES)
    places = keep(p for p in heard + lexicon if p)
    sides = keep(phrase for phrase, side in SIDES.items() if side is not None)
    presentatives = [s for s, meaning in REWRITES.items() if meaning in _PRESENTATIVE_MEANINGS]
    modifiers = [(word,) for word in sorted(RELATION_MODIFIERS - {"is", "are"})]
    leading = [(word,) for word in sorted(DISFLUENCIES)] + list(_LEADING)
    rules: dict[str, tuple[Alternative, ...]] = {
        "utterance": (("<clause>",), ("<clause>", "<and>", "<clause>")),
        "clause": _FORMS,
        "and": (("and",),),
        "lead": ((), *keep(p for p in leading if p[0] in FILLERS | DISFLUENCIES)),
        "trail": ((), *keep(_TRAILING)),
        "presentative": keep([*_BARE_PRESENTATIVES, *sorted(presentatives)]),
        "copula": _COPULAS,
        "article": keep(sorted((a,) for a in ARTICLES)),
        "place": places,
        "np": (("<article>", "<place>"),),
        "landmark": (("<np>",), ("here",)),
        "relation": keep(sorted(phrase for phrase, _ in RELATION_PHRASES if _reads(phrase))),
        "modifier": ((), *keep([*modifiers, *MODIFIER_PHRASES])),
        "side": ((), ("<sided>",)),
        "sided": sides,
    }
    names = tuple(" ".join(place) for place in places)
    return Grammar(rules, names, tuple(sorted(unknown)))


def _reads(relation: Alternative) -> bool:
    """The parser reads the relation phrase after a copula: the grammar holds only the
    lexicon's relation phrases that the parser actually reads."""
    return parse(" ".join(("the lab is", *relation, "the gym"))).understood
