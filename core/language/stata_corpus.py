"""The Stata route-direction corpus (Kollar et al. HRI 2010) and the parser's score on it.

The corpus (``sample_tours/sources/stata/directions``, see its README) has two
spreadsheets, "Direction understanding subjects Floor {1,8} (Final).ods", with one row per
subject and one free-text direction per route column, and one annotation file per subject
row, ``annotations/annotations.stefie10.<ods name>.<row>.xml``. Its ``<instruction>`` k
belongs to route column k; each ``<annotation>`` is one SDC whose verb, spatialRelation,
landmark and figure are character spans [start, end) into that cell's text (start = end
means empty). A cell's paragraphs are joined with "\\n", which the offsets assume.

Evaluation (``evaluate_parser``). Only SDCs whose annotated relation maps to a supported
relation (``canonical_relation(span) is not None``) are scored. Each is scored in the
sentence that contains its relation span (sentences end at . ! ? or a line break). The
sentence is cut by the parser's own segmenter and every segment the parser can read adds
its allocentric clauses as predictions; unreadable segments add nothing. Per sentence,
predictions and annotated SDCs are matched one to one:

* relation hit: the predicted canonical relation equals ``canonical_relation(span)``;
* landmark hit: the canonical labels are equal, or the Jaccard overlap of their word sets
  is at least 0.5, not counting articles and the function words of ``_FUNCTION_WORDS``
  ("on", "of", "left", ...). Only SDCs with an annotated landmark count here.

Precision = hits / predicted clauses, recall = hits / annotated SDCs (0 when a count is 0).
Most directions are imperative ("walk through the door"), which the parser refuses on
purpose, so recall is expected to be low.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
import zipfile
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from core.errors import SemanticMapsError
from core.language.lexicon import ARTICLES, canonical_label, canonical_relation, tokens
from core.language.parser import Clause, read_segment, split_segments
from core.tours.samples import sample_tours_dir


def default_corpus_dir() -> Path:
    """The Stata route-direction corpus shipped with the sample tours' sources."""
    return sample_tours_dir() / "sources" / "stata" / "directions"


LANDMARK_OVERLAP = 0.5
_ODS = {
    "table": "urn:oasis:names:tc:opendocument:xmlns:table:1.0",
    "text": "urn:oasis:names:tc:opendocument:xmlns:text:1.0",
}
_REPEAT = f"{{{_ODS['table']}}}number-columns-repeated"
_FIRST_ROUTE_COLUMN = 3  # Timestamp, Which Subject?, Which Floor?, then the routes
# Not counted in the landmark overlap: they say where, not which place ("on the right").
_FUNCTION_WORDS = frozenset(
    {
        "on",
        "in",
        "of",
        "to",
        "at",
        "with",
        "for",
        "from",
        "and",
        "or",
        "your",
        "my",
        "this",
        "that",
        "left",
        "right",
        "hand",
        "side",
    }
)
_SENTENCE = re.compile(r"[^.!?\n]+[.!?]*")

Span = tuple[int, int]


class CorpusError(SemanticMapsError):
    """The route-direction corpus is missing or malformed."""


@dataclass(frozen=True)
class AnnotatedSDC:
    """One hand-annotated SDC and the direction text it was annotated in."""

    source: str  # spreadsheet file name
    subject: int  # 0-based subject row
    route: str  # route column header, e.g. "R17 to R5"
    text: str  # the whole direction (one spreadsheet cell)
    relation_span: Span
    landmark_span: Span
    figure_span: Span
    verb_span: Span

    def span_text(self, span: Span) -> str:
        return self.text[span[0] : span[1]]

    @property
    def relation(self) -> str:
        return self.span_text(self.relation_span)

    @property
    def landmark(self) -> str:
        return self.span_text(self.landmark_span)

    @property
    def figure(self) -> str:
        return self.span_text(self.figure_span)


@dataclass(frozen=True)
class ParserScores:
    """How well the parser recovers annotated relations and landmarks."""

    sdcs: int  # all annotated SDCs read
    evaluated: int  # those whose relation is supported
    with_landmark: int  # evaluated SDCs with an annotated landmark
    sentences: int  # sentences holding an evaluated SDC
    sentences_with_clauses: int
    predicted: int  # allocentric clauses the parser produced in those sentences
    relation_hits: int
    landmark_hits: int
    gold_relations: tuple[tuple[str, int], ...]

    @property
    def relation_precision(self) -> float:
        return _ratio(self.relation_hits, self.predicted)

    @property
    def relation_recall(self) -> float:
        return _ratio(self.relation_hits, self.evaluated)

    @property
    def relation_f1(self) -> float:
        return _f1(self.relation_precision, self.relation_recall)

    @property
    def landmark_precision(self) -> float:
        return _ratio(self.landmark_hits, self.predicted)

    @property
    def landmark_recall(self) -> float:
        return _ratio(self.landmark_hits, self.with_landmark)

    @property
    def landmark_f1(self) -> float:
        return _f1(self.landmark_precision, self.landmark_recall)


def read_corpus(folder: Path) -> list[AnnotatedSDC]:
    """Every annotated SDC of every "(Final).ods" spreadsheet in ``folder``."""
    sheets = sorted(Path(folder).glob("*(Final).ods"))
    if not sheets:
        raise CorpusError(f"{folder}: no '* (Final).ods' direction spreadsheets")
    return [sdc for sheet in sheets for sdc in _read_sheet(sheet)]


def _read_sheet(sheet: Path) -> list[AnnotatedSDC]:
    header, *subjects = _ods_rows(sheet)
    routes = header[_FIRST_ROUTE_COLUMN:]
    sdcs = []
    for row, cells in enumerate(subjects):
        path = sheet.parent / "annotations" / f"annotations.stefie10.{sheet.name}.{row}.xml"
        if not path.exists():
            raise CorpusError(f"{path}: missing annotation file for subject row {row}")
        instructions = ET.parse(path).getroot().findall("instruction")
        if len(instructions) > len(routes):
            raise CorpusError(f"{path}: {len(instructions)} instructions, {len(routes)} routes")
        for column, instruction in enumerate(instructions):
            text = cells[_FIRST_ROUTE_COLUMN + column]
            for annotation in instruction.findall("annotation"):
                spans = {
                    slot: _span(annotation, slot, text, path)
                    for slot in ("spatialRelation", "landmark", "figure", "verb")
                }
                sdcs.append(
                    AnnotatedSDC(
                        sheet.name,
                        row,
                        routes[column],
                        text,
                        spans["spatialRelation"],
                        spans["landmark"],
                        spans["figure"],
                        spans["verb"],
                    )
                )
    return sdcs


def _ods_rows(sheet: Path) -> list[list[str]]:
    """The first sheet's non-empty rows as cell texts (paragraphs joined with newlines)."""
    try:
        root = ET.fromstring(zipfile.ZipFile(sheet).read("content.xml"))
    except (zipfile.BadZipFile, KeyError, ET.ParseError) as error:
        raise CorpusError(f"{sheet}: not a readable OpenDocument spreadsheet ({error})") from None
    table = root.find(".//table:table", _ODS)
    rows = []
    for row in table.findall("table:table-row", _ODS):
        cells: list[str] = []
        for cell in row.findall("table:table-cell", _ODS):
            text = "\n".join("".join(p.itertext()) for p in cell.findall("text:p", _ODS))
            cells += [text] * min(int(cell.get(_REPEAT, "1")), 64)
        if any(cell.strip() for cell in cells):
            rows.append(cells)
    return rows


def _span(annotation: ET.Element, slot: str, text: str, path: Path) -> Span:
    element = annotation.find(slot)
    if element is None:
        return (0, 0)
    start, end = int(element.get("start", 0)), int(element.get("end", 0))
    if not 0 <= start <= end <= len(text):
        raise CorpusError(f"{path}: {slot} span [{start}, {end}) outside a {len(text)}-char text")
    return (start, end)


def evaluate_parser(sdcs: list[AnnotatedSDC]) -> ParserScores:
    """Relation and landmark precision/recall of the parser on the supported SDCs."""
    scored = [sdc for sdc in sdcs if canonical_relation(sdc.relation) is not None]
    by_sentence: dict[tuple[str, int, str, Span], list[AnnotatedSDC]] = {}
    for sdc in scored:
        key = (sdc.source, sdc.subject, sdc.route, _sentence_of(sdc.text, sdc.relation_span[0]))
        by_sentence.setdefault(key, []).append(sdc)
    predicted = relation_hits = landmark_hits = with_clauses = 0
    for (_, _, _, (start, end)), gold in by_sentence.items():
        clauses = read_leniently(gold[0].text[start:end])
        predicted += len(clauses)
        with_clauses += bool(clauses)
        relation_hits += _relation_hits(clauses, gold)
        landmark_hits += _landmark_hits(clauses, [sdc for sdc in gold if sdc.landmark.strip()])
    counts = Counter(canonical_relation(sdc.relation) for sdc in scored)
    return ParserScores(
        len(sdcs),
        len(scored),
        sum(1 for s in scored if s.landmark.strip()),
        len(by_sentence),
        with_clauses,
        predicted,
        relation_hits,
        landmark_hits,
        tuple(sorted(counts.items(), key=lambda item: -item[1])),
    )


def read_leniently(sentence: str) -> list[Clause]:
    """The allocentric clauses of the segments the parser can read; the rest add nothing."""
    clauses: list[Clause] = []
    previous = None
    for words in split_segments(sentence):
        read = read_segment(words, previous)
        previous = read if isinstance(read, Clause) else None
        if isinstance(read, Clause) and read.kind == "allocentric":
            clauses.append(read)
    return clauses


def landmarks_match(predicted: str, annotated: str) -> bool:
    """Same canonical label, or word-set Jaccard overlap >= ``LANDMARK_OVERLAP``."""
    a, b = canonical_label(predicted), canonical_label(annotated)
    if a == b:
        return bool(a)
    words_a, words_b = _content_words(a), _content_words(b)
    union = words_a | words_b
    return bool(union) and len(words_a & words_b) / len(union) >= LANDMARK_OVERLAP


def _relation_hits(clauses: list[Clause], gold: list[AnnotatedSDC]) -> int:
    wanted = Counter(canonical_relation(sdc.relation) for sdc in gold)
    found = Counter(clause.relation for clause in clauses)
    return sum(min(count, found[relation]) for relation, count in wanted.items())


def _landmark_hits(clauses: list[Clause], gold: list[AnnotatedSDC]) -> int:
    unused = list(clauses)
    hits = 0
    for sdc in gold:
        match = next((c for c in unused if landmarks_match(c.landmark or "", sdc.landmark)), None)
        if match is not None:
            unused.remove(match)
            hits += 1
    return hits


def _sentence_of(text: str, offset: int) -> Span:
    for match in _SENTENCE.finditer(text):
        if match.start() <= offset < match.end():
            return match.span()
    return (0, len(text))


def _content_words(label: str) -> set[str]:
    return {word for word in tokens(label) if word not in ARTICLES | _FUNCTION_WORDS}


def _ratio(hits: int, total: int) -> float:
    return hits / total if total else 0.0


def _f1(precision: float, recall: float) -> float:
    return 2 * precision * recall / (precision + recall) if precision + recall else 0.0


def format_scores(scores: ParserScores) -> str:
    """The scores, one fact a line."""
    relations = ", ".join(f"{relation} {count}" for relation, count in scores.gold_relations)
    return "\n".join(
        [
            f"annotated SDCs: {scores.sdcs}",
            f"evaluated (supported relation): {scores.evaluated} ({relations})",
            f"sentences: {scores.sentences}, with a parsed clause: {scores.sentences_with_clauses}",
            f"predicted allocentric clauses: {scores.predicted}",
            f"relation: precision {scores.relation_precision:.3f} recall "
            f"{scores.relation_recall:.3f} F1 {scores.relation_f1:.3f} "
            f"({scores.relation_hits} hits)",
            f"landmark: precision {scores.landmark_precision:.3f} recall "
            f"{scores.landmark_recall:.3f} F1 {scores.landmark_f1:.3f} "
            f"({scores.landmark_hits} hits of {scores.with_landmark} annotated landmarks)",
        ]
    )


def main_eval(folder: Path | None) -> tuple[int, str]:
    """For the CLI: score the parser on the corpus (default: the copy in sample_tours)."""
    folder = default_corpus_dir() if folder is None else Path(folder)
    if not folder.is_dir():
        raise CorpusError(f"{folder}: no such corpus folder")
    from core.language.stata_phrases import evaluate_phrases

    sdcs = read_corpus(folder)
    return 0, (
        f"corpus: {folder}\nsentence level:\n"
        + format_scores(evaluate_parser(sdcs))
        + "\n"
        + evaluate_phrases(sdcs).format()
    )
