"""The recognizer's language model: sentences in the forms the parser reads, about the
places this session knows, as an ARPA trigram model (pocketsphinx's own ``ArpaBoLM``).

The forms are the paraphrase set's templates (every phrasing the parser is tested on) and
"the X is REL the Y" for every relation phrase of the lexicon; the places are the lexicon's
types and synonyms and the session's vocabulary (labels heard so far). Each template is
filled with a rotating handful of places and each place with a few short frames, so every
place is seen in every slot's context without the model growing with their product. Words
the pronouncing dictionary lacks cannot be decoded: their sentences are left out and the
words reported. ``held_out``: forms and sentences to build it without (the held-out speech
benchmark speaks them; no sentence of the model equals one of them).
"""

from __future__ import annotations

import io
import re
from collections.abc import Callable, Collection, Iterable
from dataclasses import dataclass

from pocketsphinx.lm import ArpaBoLM

from core.language.lexicon import RELATION_PHRASES, SYNONYM_PHRASES, TYPE_WORDS, tokens
from core.speech import paraphrase_forms as forms

PLACES_PER_TEMPLATE = 6
COMPOUND = "_"  # joins a several-word place into one dictionary word
DISCOUNT_MASS = 0.02  # little mass for unseen n-grams: the guide speaks in these forms
_FRAMES = (
    "this is the {x}",
    "we are in the {x}",
    "here is the {x}",
    "the {x} is down the hall",
    "the {x} is past the {y}",
    "there is a {x} next to the {y}",
    "on your left is the {x}",
)


@dataclass(frozen=True)
class DomainModel:
    """The ARPA text, the sentences it was estimated from and the words left out."""

    arpa: str
    sentences: tuple[str, ...]
    unknown_words: tuple[str, ...]
    compounds: tuple[str, ...] = ()


def domain_sentences(vocabulary: Iterable[str] = (), held_out: Collection[str] = ()) -> list[str]:
    """Normalized sentences (lower case, no punctuation) in the parser's forms, without the
    templates and written sentences of ``held_out`` and any sentence equal to one of them."""
    places = _places(vocabulary)
    templates = [template for template in _templates() if template not in held_out]
    sentences = {
        _normal(template.format(x=places[i], y=places[-1 - i], X=places[i], x_cut=places[i][:3]))
        for index, template in enumerate(templates)
        for i in _rotation(index, len(places))
    }
    for i, place in enumerate(places):
        other = places[(i + 1) % len(places)]
        sentences |= {_normal(frame.format(x=place, y=other)) for frame in _FRAMES}
    sentences |= {_normal(text) for text, _ in forms.WRITTEN if text not in held_out}
    sentences |= {_normal(text) for text in forms.REFUSALS if text not in held_out}
    sentences -= {_normal(text) for text in held_out}
    return sorted(sentence for sentence in sentences if sentence)


def build_model(
    vocabulary: Iterable[str],
    known: Callable[[str], bool],
    held_out: Collection[str] = (),
    compound: bool = True,
) -> DomainModel:
    """The domain model over ``vocabulary``; ``known(word)``: the dictionary has it.

    ``compound``: every several-word place is one word of the model ("robotics_lab",
    pronounced as its words in turn; the recognizer adds it to the dictionary), so the
    decoder picks a place as a whole or not at all: no "robotics lobby" from the parts of
    two places. False: the places' words separately (as before; kept to compare)."""
    sentences, unknown = [], set()
    names = [place for place in _places(vocabulary) if " " in place] if compound else []
    join = _joiner(names)
    for sentence in domain_sentences(vocabulary, held_out):
        sentence = join(sentence)
        parts = {part for word in sentence.split() for part in word.split(COMPOUND)}
        missing = {part for part in parts if not known(part)}
        unknown |= missing
        if not missing:
            sentences.append(sentence)
    model = ArpaBoLM(text="\n".join(sentences), add_start=True, discount_mass=DISCOUNT_MASS)
    model.compute()
    out = io.StringIO()
    model.write(out)
    used = sorted({word for sentence in sentences for word in sentence.split() if COMPOUND in word})
    return DomainModel(out.getvalue(), tuple(sentences), tuple(sorted(unknown)), tuple(used))


def compounded(sentence: str, names: Iterable[str]) -> str:
    """``sentence`` with every several-word place of ``names`` joined into one word
    ("the robotics_lab"), longest first."""
    return _joiner(names)(sentence)


def _joiner(names: Iterable[str]) -> Callable[[str], str]:
    """``compounded`` over ``names``, its pattern made once for many sentences."""
    ordered = sorted(set(names), key=len, reverse=True)
    if not ordered:
        return lambda sentence: sentence
    pattern = re.compile(r"(?<!\S)(?:" + "|".join(re.escape(name) for name in ordered) + r")(?!\S)")
    return lambda sentence: pattern.sub(_joined, sentence)


def _joined(match: re.Match[str]) -> str:
    return match.group(0).replace(" ", COMPOUND)


def _places(vocabulary: Iterable[str]) -> list[str]:
    heard = [" ".join(tokens(label)) for label in vocabulary]
    known = sorted(set(TYPE_WORDS) | set(SYNONYM_PHRASES) | set(forms.PLACES))
    known += list(forms.LANDMARKS)
    return list(dict.fromkeys(label for label in heard + known if label))


def _templates() -> list[str]:
    templates = list(forms.EGO_FORMS) + list(forms.RUN_TOGETHER)
    for table in (
        forms.DESCRIBED_FORMS,
        forms.ALLO_FORMS,
        forms.DEICTIC_FORMS,
        forms.POINTING_FORMS,
        forms.SIDED_FORMS,
        forms.DISFLUENT_FORMS,
    ):
        templates += [row[0] for row in table]
    relations = sorted({" ".join(variant) for variant, _ in RELATION_PHRASES})
    templates += [f"the {{x}} is {relation} the {{y}}" for relation in relations]
    return templates


def _rotation(index: int, count: int) -> list[int]:
    return [(index * PLACES_PER_TEMPLATE + k) % count for k in range(PLACES_PER_TEMPLATE)]


def _normal(text: str) -> str:
    return " ".join(tokens(text))
