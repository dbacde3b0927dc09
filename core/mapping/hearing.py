"""What the guide said, read at the node where it was heard.

Every utterance is parsed into spatial description clauses (``core.language.parser``). Egocentric
clauses label the current node (Δα = 1, paper 4.3); allocentric ones become queued
descriptions that the grounder applies when the map can ground them. Each utterance leaves
an event saying what became of it: not understood (why), labelled, or queued.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from core.language.parser import parse
from core.mapping.allocentric import QueuedDescription
from core.mapping.labels import Vocabulary
from core.mapping.nodes import Node

LanguageStatus = Literal["not_understood", "labelled", "queued", "grounded"]


@dataclass(frozen=True)
class LanguageEvent:
    """What became of one utterance (or of a queued description, when it grounds)."""

    node: int
    text: str
    status: LanguageStatus
    clauses: tuple[dict, ...] = ()
    detail: str = ""


@dataclass(frozen=True)
class Heard:
    """The language of one node: labels for the node itself, descriptions to ground."""

    labels: tuple[str, ...] = ()
    descriptions: tuple[QueuedDescription, ...] = ()
    events: tuple[LanguageEvent, ...] = field(default=())


def hear(node: Node, vocabulary: Vocabulary) -> Heard:
    """Parse the node's utterances; egocentric labels join the vocabulary at once."""
    labels, descriptions, events = [], [], []
    for utterance in node.utterances:
        result = parse(utterance.text)
        clauses = tuple(result.to_json()["clauses"])
        if not result.understood:
            events.append(
                LanguageEvent(
                    node.id, utterance.text, "not_understood", clauses, result.reason or ""
                )
            )
            continue
        for clause in result.clauses:
            if clause.kind == "egocentric":
                vocabulary.index(clause.figure)
                labels.append(clause.figure)
            else:
                descriptions.append(QueuedDescription(clause, utterance.text, node.id))
        queued = any(c.kind == "allocentric" for c in result.clauses)
        status: LanguageStatus = "queued" if queued else "labelled"
        events.append(LanguageEvent(node.id, utterance.text, status, clauses))
    return Heard(tuple(labels), tuple(descriptions), tuple(events))
