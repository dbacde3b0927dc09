"""The Stata route-direction corpus (Kollar et al. HRI 2010): annotated SDCs in real text.

The corpus (``sample_tours/sources/stata/directions``, see its README) has two
spreadsheets, "Direction understanding subjects Floor {1,8} (Final).ods", with one row per
subject and one free-text direction per route column, and one annotation file per subject
row, ``annotations/annotations.stefie10.<ods name>.<row>.xml``. Its ``<instruction>`` k
belongs to route column k; each ``<annotation>`` is one SDC whose verb, spatialRelation,
landmark and figure are character spans [start, end) into that cell's text (start = end
means empty). A cell's paragraphs are joined with "\\n", which the offsets assume.

The parser's scores on it: ``stata_sentences`` (whole directions) and ``stata_phrases``
(each annotated spatial phrase on its own).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

from core.errors import SemanticMapsError
from core.tours.samples import sample_tours_dir

_ODS = {
    "table": "urn:oasis:names:tc:opendocument:xmlns:table:1.0",
    "text": "urn:oasis:names:tc:opendocument:xmlns:text:1.0",
}
_REPEAT = f"{{{_ODS['table']}}}number-columns-repeated"
_FIRST_ROUTE_COLUMN = 3  # Timestamp, Which Subject?, Which Floor?, then the routes
_SLOTS = ("spatialRelation", "landmark", "figure", "verb")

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


def default_corpus_dir() -> Path:
    """The Stata route-direction corpus shipped with the sample tours' sources."""
    return sample_tours_dir() / "sources" / "stata" / "directions"


def read_corpus(folder: Path) -> list[AnnotatedSDC]:
    """Every annotated SDC of every "(Final).ods" spreadsheet in ``folder``."""
    if not Path(folder).is_dir():
        raise CorpusError(f"{folder}: no such corpus folder")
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
                spans = [_span(annotation, slot, text, path) for slot in _SLOTS]
                sdcs.append(AnnotatedSDC(sheet.name, row, routes[column], text, *spans))
    return sdcs


def _ods_rows(sheet: Path) -> list[list[str]]:
    """The first sheet's non-empty rows as cell texts (paragraphs joined with newlines)."""
    try:
        root = ET.fromstring(zipfile.ZipFile(sheet).read("content.xml"))
    except (zipfile.BadZipFile, KeyError, ET.ParseError) as error:
        raise CorpusError(f"{sheet}: not a readable OpenDocument spreadsheet ({error})") from None
    table = root.find(".//table:table", _ODS)
    if table is None:
        raise CorpusError(f"{sheet}: the spreadsheet has no table")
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
