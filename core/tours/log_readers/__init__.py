"""Readers for real robot logs (CARMEN ``.clf``/``.log``, MRPT ``.rawlog``, Freiburg
``.relations``) into the tour message stream, and their conversion into tour files.

Use ``read_log`` for (header, messages) and ``convert_log`` / ``convert_recipe`` to write a
tour; each reader module's docstring says what it reads, skips and assumes.
"""

from core.tours.log_readers.carmen import CarmenLog
from core.tours.log_readers.conversion import (
    ConversionReport,
    convert_log,
    convert_recipe,
    open_log,
    read_log,
)
from core.tours.log_readers.mrpt_rawlog import MrptRawlog
from core.tours.log_readers.reorder_buffer import ReorderBuffer

__all__ = [
    "CarmenLog",
    "ConversionReport",
    "MrptRawlog",
    "ReorderBuffer",
    "convert_log",
    "convert_recipe",
    "open_log",
    "read_log",
]
