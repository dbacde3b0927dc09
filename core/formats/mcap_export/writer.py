"""A tour (and optionally what a replay mapped) written as one MCAP file that Foxglove and any
MCAP tool open, and read back as the same tour.

Two views of the same data, JSON-encoded (``mcap``'s writer, zstd chunks):
* ``/semantic_maps/tour``: every tour message exactly as its tour line (schema
  ``semantic_maps.TourMessage``, the tour format's JSON Schema), with the header in the
  metadata record ``semantic-maps-tour``. ``tour_from_mcap`` rebuilds the tour file from
  these alone, so ``convert tour.jsonl.gz tour.mcap`` and back gives the same messages.
* Foxglove well-known schemas for viewing (``tour_channels``, ``map_channels``).
Message log times are tour times in nanoseconds (times before 0 are logged at 0).
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import McapReader, make_reader
from mcap.writer import Writer

from core.errors import TourFormatError
from core.formats.mcap_export.foxglove_schemas import schema_bytes
from core.formats.mcap_export.map_channels import MapLayers, map_messages
from core.formats.mcap_export.tour_channels import NS_PER_S, TourChannels
from core.tours.format import FORMAT_NAME, Message, TourHeader, tour_json_schema

TOUR_TOPIC = "/semantic_maps/tour"
TOUR_SCHEMA = "semantic_maps.TourMessage"
HEADER_METADATA = FORMAT_NAME
LIBRARY = "semantic-maps core.formats.mcap_export"


class _Channels:
    """Registers each schema and topic once; writes JSON messages."""

    def __init__(self, writer: Writer) -> None:
        self.writer = writer
        self.schemas: dict[str, int] = {}
        self.channels: dict[str, int] = {}
        self.counts: Counter[str] = Counter()

    def add_schema(self, name: str, data: bytes) -> None:
        self.schemas[name] = self.writer.register_schema(name, "jsonschema", data)

    def write(self, topic: str, schema: str, t_s: float, data: bytes) -> None:
        if schema not in self.schemas:
            self.add_schema(schema, schema_bytes(schema))
        if topic not in self.channels:
            self.channels[topic] = self.writer.register_channel(topic, "json", self.schemas[schema])
        ns = max(round(t_s * NS_PER_S), 0)
        self.writer.add_message(self.channels[topic], ns, data, ns, self.counts[topic])
        self.counts[topic] += 1


def export_tour_mcap(
    tour: str | Path, out: str | Path, layers: MapLayers | None = None
) -> dict[str, int]:
    """Write a tour file as MCAP, with the map layers of a replay if given; messages per topic."""
    from core.tours.io import TourReader, encode_line

    with TourReader(tour) as reader, Path(out).open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="", library=LIBRARY)
        header = reader.header
        writer.add_metadata(HEADER_METADATA, {"header": header.model_dump_json()})
        channels = _Channels(writer)
        channels.add_schema(TOUR_SCHEMA, json.dumps(tour_json_schema()).encode())
        foxglove = TourChannels(header)
        t_last = 0.0
        for message in reader:
            t_last = message.t
            channels.write(TOUR_TOPIC, TOUR_SCHEMA, message.t, encode_line(message).encode())
            for topic, schema, body in foxglove.messages(message):
                channels.write(topic, schema, message.t, json.dumps(body).encode())
        if layers is not None:
            for topic, schema, body in map_messages(layers):
                channels.write(topic, schema, max(layers.t_s, t_last), json.dumps(body).encode())
        writer.finish()
    return dict(channels.counts)


def _header(reader: McapReader) -> TourHeader | None:
    for record in reader.iter_metadata():
        if record.name == HEADER_METADATA:
            return TourHeader.model_validate_json(record.metadata["header"])
    return None


def is_tour_mcap(path: str | Path) -> bool:
    """Whether an MCAP file was written by ``export_tour_mcap`` (has the tour header)."""
    try:
        with Path(path).open("rb") as stream:
            return _header(make_reader(stream)) is not None
    except (McapError, OSError, ValueError, KeyError):
        return False


def read_tour_mcap(path: str | Path) -> tuple[TourHeader, Iterator[Message]]:
    """The tour an MCAP file carries: (header, messages in order)."""
    from core.tours.io import parse_message

    path = Path(path)
    with path.open("rb") as stream:
        header = _header(make_reader(stream))
    if header is None:
        raise TourFormatError(path, None, f"no {HEADER_METADATA!r} metadata: not a tour MCAP")

    def messages() -> Iterator[Message]:
        with path.open("rb") as stream:
            reader = make_reader(stream)
            for k, (_, _, record) in enumerate(reader.iter_messages(topics=[TOUR_TOPIC])):
                yield parse_message(record.data.decode("utf-8"), path, k + 2)

    return header, messages()


def tour_from_mcap(path: str | Path, out: str | Path) -> int:
    """Write the tour an exported MCAP carries as a tour file; the count of messages."""
    from core.tours.io import TourWriter

    header, messages = read_tour_mcap(path)
    written = 0
    with TourWriter(Path(out), header) as writer:
        for message in messages:
            writer.write(message)
            written += 1
    return written
