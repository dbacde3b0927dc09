"""Reading a binary log front to back while knowing the byte offset, for exact errors.

Errors are TourFormatError with ``unit="byte offset"``: the offset of the object being read
(``at_object=True``) or of the field where the problem was found.
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import NoReturn

from core.errors import TourFormatError
from core.tours.log_readers.source_files import BinaryFile

OBJECT_START_FLAG = 0x80
OBJECT_END = 0x88
MAX_LABEL_BYTES = 4096


class ByteCursor:
    """A forward-only reader of MRPT-serialized objects over a byte stream."""

    def __init__(self, stream: BinaryFile, path: Path) -> None:
        self.stream = stream
        self.path = path
        self.offset = 0
        self.object_offset = 0

    def fail(self, reason: str, at_object: bool = False) -> NoReturn:
        """Raise TourFormatError at the current field (or the current object's start)."""
        where = self.object_offset if at_object else self.offset
        raise TourFormatError(self.path, where, reason, unit="byte offset")

    def read(self, size: int) -> bytes:
        """Exactly ``size`` bytes, or an error saying the file is truncated."""
        try:
            data = self.stream.read(size)
        except (OSError, EOFError) as error:
            self.fail(f"unreadable ({error})")
        if len(data) != size:
            self.fail(f"truncated: wanted {size} bytes, the file has {len(data)} more")
        self.offset += size
        return data

    def unpack(self, layout: str) -> tuple:
        """Fields of a struct layout such as ``'<3d'``."""
        return struct.unpack(layout, self.read(struct.calcsize(layout)))

    def _header_at(self, first: int) -> tuple[str, int]:
        if not first & OBJECT_START_FLAG:
            self.fail(f"expected an object start byte (0x80 | name length), got 0x{first:02x}")
        try:
            name = self.read(first & ~OBJECT_START_FLAG).decode("ascii")
        except UnicodeDecodeError:
            self.fail("class name is not ASCII", at_object=True)
        (version,) = self.unpack("<B")
        return name, version

    def object_header(self) -> tuple[str, int] | None:
        """(class name, version) of the next top-level object; None at the end of the file."""
        self.object_offset = self.offset
        first = self.stream.read(1)
        if not first:
            return None
        self.offset += 1
        return self._header_at(first[0])

    def expect_object(self, name: str, version: int) -> None:
        """Read a nested object's header and check its class and version."""
        start = self.offset
        (first,) = self.unpack("<B")
        found = self._header_at(first)
        if found != (name, version):
            raise TourFormatError(
                self.path,
                start,
                f"expected nested {name} v{version}, found {found[0]} v{found[1]}",
                unit="byte offset",
            )

    def expect_end(self, name: str) -> None:
        """Read an object's end byte; anything but 0x88 means the layout was misread."""
        (end,) = self.unpack("<B")
        if end != OBJECT_END:
            self.offset -= 1
            self.fail(f"bad end byte 0x{end:02x} after {name} (expected 0x88)")

    def label(self) -> str:
        """A uint32 length-prefixed ASCII string."""
        (size,) = self.unpack("<I")
        if size > MAX_LABEL_BYTES:
            self.fail(f"implausible string length {size}")
        return self.read(size).decode("ascii", errors="replace")
