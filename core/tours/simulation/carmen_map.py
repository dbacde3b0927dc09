"""CARMEN map files: binary ``.cmf`` occupancy grids and text ``.tag`` region files.

A ``.cmf`` file is optional ``#`` comment lines, the 17-byte magic ``CARMENMAPFILEv020``,
then chunks ``uint8 type, int32 size, char[10] label, data`` (little-endian; ``size`` counts
the label and the data). The GRIDMAP chunk (type 0x01) holds ``int32 size_x, int32 size_y,
float32 resolution`` then ``size_x * size_y`` float32 cells, x-major (cell (x, y) is at
``x * size_y + y``). Other chunks (CREATOR 0x20, OFFLIMITS, ...) are skipped.

Cell values: in the Stata maps checked (floor 8 full, 596 x 945 @ 0.1 m, and floor 1
small, 446 x 456 @ 0.3 m) every known cell lies in [0, 1] and is the *probability that the
cell is occupied*: 0 is free, values near 1 are walls; -1 marks cells never observed.

A ``.tag`` file has one tag a line, ``tag:NAME polygon:x,y:x,y:...:`` or
``tag:NAME point:x,y:``, in map-cell coordinates; metres are ``cell * resolution``.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.errors import ConfigError

MAGIC = b"CARMENMAPFILEv020"
GRIDMAP_CHUNK = 0x01
_CHUNK_HEAD = struct.Struct("<Bi10s")
_GRID_HEAD = struct.Struct("<iif")

STATA_MAP_ATTRIBUTION = (
    "Stata Center map and region tags from MIT's SLU repository (github.com/stefie10/slu_hri),"
    " maps made by S. Hemachandra; that repository states no license for them."
)


@dataclass(frozen=True)
class CarmenGridMap:
    """A CARMEN occupancy grid: ``occupancy[ix, iy]`` is P(occupied) in [0, 1], -1 unknown."""

    occupancy: np.ndarray
    resolution_m: float
    path: str

    @property
    def size_x(self) -> int:
        return int(self.occupancy.shape[0])

    @property
    def size_y(self) -> int:
        return int(self.occupancy.shape[1])


@dataclass(frozen=True)
class CarmenTag:
    """One tag of a ``.tag`` file, converted to world metres (``kind``: polygon or point).

    Real files hold degenerate "polygons" of one or two points; the reader keeps them and
    the world builder rejects them only when one is used as a region.
    """

    name: str
    kind: str
    points_m: tuple[tuple[float, float], ...]


def _skip_text_header(data: bytes, path: Path) -> int:
    """Byte offset just past the magic, after any ``#`` comment lines."""
    offset = 0
    while data.startswith(b"#", offset):
        end = data.find(b"\n", offset)
        if end < 0:
            raise ConfigError(f"{path}: comment header never ends (no newline)")
        offset = end + 1
    if not data.startswith(MAGIC, offset):
        found = data[offset : offset + len(MAGIC)]
        raise ConfigError(
            f"{path}: byte {offset}: not a CARMEN map: expected {MAGIC.decode()!r}, found {found!r}"
        )
    return offset + len(MAGIC)


def _parse_gridmap(data: bytes, offset: int, size: int, path: Path) -> CarmenGridMap:
    """Decode the GRIDMAP chunk body (after its label) at ``offset`` of ``size`` bytes."""
    if size < _GRID_HEAD.size:
        raise ConfigError(f"{path}: byte {offset}: GRIDMAP chunk too short ({size} bytes)")
    size_x, size_y, resolution = _GRID_HEAD.unpack_from(data, offset)
    if size_x <= 0 or size_y <= 0 or not resolution > 0.0:
        raise ConfigError(
            f"{path}: byte {offset}: bad GRIDMAP header: size {size_x} x "
            f"{size_y}, resolution {resolution}"
        )
    needed = _GRID_HEAD.size + 4 * size_x * size_y
    if size < needed:
        raise ConfigError(
            f"{path}: byte {offset}: GRIDMAP of {size_x} x {size_y} cells "
            f"needs {needed} bytes, chunk has {size}"
        )
    cells = np.frombuffer(data, dtype="<f4", count=size_x * size_y, offset=offset + _GRID_HEAD.size)
    occupancy = cells.reshape(size_x, size_y).astype(np.float32)
    occupancy.setflags(write=False)
    # float32 0.1 is 0.10000000149: keep the decimal the map's author wrote
    resolution_m = float(f"{resolution:.7g}")
    return CarmenGridMap(occupancy=occupancy, resolution_m=resolution_m, path=str(path))


def read_carmen_map(path: str | Path) -> CarmenGridMap:
    """Read the GRIDMAP of a CARMEN ``.cmf`` file; ConfigError names the path and the fault."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as error:
        raise ConfigError(f"{path}: cannot read map file ({error.strerror})") from error
    offset = _skip_text_header(data, path)
    while offset < len(data):
        if offset + _CHUNK_HEAD.size > len(data):
            raise ConfigError(f"{path}: byte {offset}: truncated chunk header")
        kind, size, _label = _CHUNK_HEAD.unpack_from(data, offset)
        body = offset + _CHUNK_HEAD.size
        if size < 10 or offset + 5 + size > len(data):
            raise ConfigError(
                f"{path}: byte {offset}: chunk type {kind:#04x} claims {size} "
                f"bytes, file has {len(data) - offset - 5} left"
            )
        if kind == GRIDMAP_CHUNK:
            return _parse_gridmap(data, body, size - 10, path)
        offset += 5 + size
    raise ConfigError(f"{path}: no GRIDMAP chunk (type 0x01) in the file")


def _parse_tag_line(line: str, resolution_m: float, where: str) -> CarmenTag:
    fields = line.strip().split(" ", 1)
    if len(fields) != 2 or not fields[0].startswith("tag:"):
        raise ConfigError(f"{where}: expected 'tag:NAME polygon:...' or 'tag:NAME point:...'")
    name = fields[0][len("tag:") :]
    kind, _, rest = fields[1].partition(":")
    if kind not in ("polygon", "point"):
        raise ConfigError(f"{where}: tag {name!r}: unknown shape {kind!r}")
    try:
        cells = [tuple(float(v) for v in pair.split(",")) for pair in rest.split(":") if pair]
    except ValueError:
        raise ConfigError(f"{where}: tag {name!r}: coordinates must be 'x,y' numbers") from None
    if not cells or any(len(c) != 2 for c in cells):
        raise ConfigError(f"{where}: tag {name!r}: coordinates must be 'x,y' pairs")
    points_m = tuple((x * resolution_m, y * resolution_m) for x, y in cells)
    return CarmenTag(name=name, kind=kind, points_m=points_m)


def read_carmen_tags(path: str | Path, resolution_m: float) -> list[CarmenTag]:
    """Read a ``.tag`` file; map-cell coordinates become metres (``cell * resolution_m``)."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigError(f"{path}: cannot read tag file ({error})") from error
    return [
        _parse_tag_line(line, resolution_m, f"{path}:{number}")
        for number, line in enumerate(lines, start=1)
        if line.strip()
    ]
