"""JSON Schema of each message type (the MCAP channel schema)."""

from __future__ import annotations

import functools

import msgspec
import msgspec.json

from bus_schemas.messages import MESSAGE_TYPES


@functools.cache
def json_schema(tag: str) -> bytes:
    """The JSON Schema document of a schema tag, as UTF-8 bytes. Raises KeyError if unknown."""
    schema = msgspec.json.schema(MESSAGE_TYPES[tag])
    schema["title"] = tag
    return msgspec.json.encode(schema, order="sorted")
