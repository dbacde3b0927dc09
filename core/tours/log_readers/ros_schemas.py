"""Decoding ROS messages from the schema text that travels with them (an MCAP schema record,
a Foxglove bridge's channel advertisement): ``ros2msg``/``ros1msg`` definitions (the message
and, after ``===`` separator lines, every type it nests) or ``ros2idl``, read by rosbags.

One typestore per schema, since a ROS 1 and a ROS 2 ``std_msgs/Header`` differ; messages
are ``cdr`` (ROS 2) or ``ros1`` serialized. Type names come out in the ROS 2 spelling.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Any

from rosbags.serde import SerdeError
from rosbags.typesys import Stores, TypesysError, get_types_from_idl, get_types_from_msg
from rosbags.typesys import get_typestore as make_typestore
from rosbags.typesys.store import Typestore

from core.tours.log_readers.ros_messages import normalized_type

MESSAGE_ENCODINGS = ("cdr", "ros1")
SCHEMA_ENCODINGS = ("ros2msg", "ros1msg", "ros2idl")
DECODE_ERRORS = (SerdeError, TypesysError, struct.error, ValueError, KeyError, IndexError)


class SchemaError(ValueError):
    """A schema or encoding the ROS decoders cannot read."""


@dataclass(frozen=True)
class RosSchema:
    """A message type as it travels: name, schema encoding and definition text."""

    name: str
    encoding: str
    text: str

    @property
    def msgtype(self) -> str:
        return normalized_type(self.name)


def typestore_of(schema: RosSchema) -> Typestore:
    """The types one schema defines (the message and everything it nests)."""
    if schema.encoding not in SCHEMA_ENCODINGS:
        raise SchemaError(f"schema encoding {schema.encoding!r} is not a ROS message definition")
    try:
        if schema.encoding == "ros2idl":
            types = get_types_from_idl(schema.text)
        else:
            types = get_types_from_msg(schema.text, schema.msgtype)
        store = make_typestore(Stores.EMPTY)
        store.register(types)
    except (TypesysError, ValueError, KeyError) as error:
        raise SchemaError(f"cannot read the {schema.name} definition: {error}") from error
    return store


class RosDecoder:
    """Decodes messages of many schemas, building each schema's typestore once."""

    def __init__(self) -> None:
        self._stores: dict[RosSchema, Typestore] = {}

    def decode(self, schema: RosSchema, message_encoding: str, data: bytes) -> Any:
        """One message; SchemaError or one of ``DECODE_ERRORS`` when it cannot be read."""
        if message_encoding not in MESSAGE_ENCODINGS:
            raise SchemaError(f"message encoding {message_encoding!r} is not ROS 1 or CDR")
        store = self._stores.get(schema)
        if store is None:
            store = self._stores[schema] = typestore_of(schema)
        if message_encoding == "cdr":
            return store.deserialize_cdr(data, schema.msgtype)
        return store.deserialize_ros1(data, schema.msgtype)
