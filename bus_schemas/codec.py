"""Canonical msgpack encoding and validating decoding of every bus message.

Canonical: struct fields in declaration order, dict keys sorted, floats as float64, so equal
messages are equal bytes. Decoding validates types; any failure is a `SchemaError` naming the
key, the schema and the field.
"""

from __future__ import annotations

import re
from typing import Any, Final, TypeVar, cast, overload

import msgspec
import numpy as np

from bus_schemas.messages import MESSAGE_TYPES, Message


def _encode_numpy_scalar(obj: Any) -> Any:
    # numpy scalars (np.float64 from array arithmetic) are not encodable as such; as Python
    # scalars they encode exactly like the floats and ints they are.
    if isinstance(obj, np.generic):
        return cast("np.generic[Any]", obj).item()
    raise NotImplementedError(f"cannot encode {type(obj).__name__} on the bus")


ENCODER: Final = msgspec.msgpack.Encoder(order="deterministic", enc_hook=_encode_numpy_scalar)
_DECODER: Final[msgspec.msgpack.Decoder[Message]] = msgspec.msgpack.Decoder(Message)
_RAW: Final = msgspec.msgpack.Decoder()
_FIELD_AT = re.compile(r"at `\$\.?([^`]*)`")
_FIELD_MISSING = re.compile(r"missing required field `([^`]*)`")
_FIELD_UNKNOWN = re.compile(r"unknown field `([^`]*)`")


class SchemaError(Exception):
    """A payload that is not a valid message: not msgpack, unknown schema, bad field.

    Attributes:
        key: The bus key the payload came on ("" when unknown).
        schema: The schema tag found in the payload ("" when none).
        field: The offending field path ("" when not about one field).
    """

    def __init__(self, key: str, schema: str, field: str, detail: str) -> None:
        parts = [f"on {key!r}" if key else "", f"schema {schema!r}" if schema else ""]
        parts.append(f"field {field!r}" if field else "")
        where = ", ".join(p for p in parts if p)
        super().__init__(f"invalid message{' ' + where if where else ''}: {detail}")
        self.key = key
        self.schema = schema
        self.field = field


def encode(message: Message) -> bytes:
    """Canonical msgpack bytes of a message (its schema tag in the `type` field)."""
    return ENCODER.encode(message)


def schema_tag(payload: bytes) -> str:
    """The `type` tag of a payload, or "" if it is not a msgpack map with a string tag."""
    try:
        raw = _RAW.decode(payload)
    except (msgspec.DecodeError, UnicodeDecodeError):
        return ""
    # a raw decode yields any msgpack value; only a map can carry the tag
    tag = cast("dict[object, object]", raw).get("type") if isinstance(raw, dict) else None
    return tag if isinstance(tag, str) else ""


_Expected = TypeVar("_Expected", bound=msgspec.Struct)


@overload
def decode(payload: bytes, key: str = "", expected: None = None) -> Message: ...
@overload
def decode(payload: bytes, key: str = "", *, expected: type[_Expected]) -> _Expected: ...
@overload
def decode(payload: bytes, key: str, expected: type[_Expected]) -> _Expected: ...


def decode(
    payload: bytes, key: str = "", expected: type[msgspec.Struct] | None = None
) -> msgspec.Struct:
    """Decode and validate a payload.

    Args:
        payload: The bytes received.
        key: The key it came on, for the error message.
        expected: If given, the message must be of this type (and is typed as one).

    Raises:
        SchemaError: Not msgpack, unknown or unexpected schema, missing/extra/mistyped fields.
    """
    try:
        message = _DECODER.decode(payload)
    except msgspec.ValidationError as exc:
        tag = schema_tag(payload)
        raise SchemaError(key, tag, _field_of(str(exc)), _explain(tag, str(exc))) from None
    except (msgspec.DecodeError, UnicodeDecodeError) as exc:
        raise SchemaError(key, "", "", f"not a msgpack message ({exc})") from None
    if expected is not None and not isinstance(message, expected):
        raise SchemaError(
            key,
            str(type(message).__struct_config__.tag or ""),
            "",
            f"expected {expected.__struct_config__.tag}",
        )
    return message


def _field_of(detail: str) -> str:
    at = _FIELD_AT.search(detail)
    prefix = at.group(1) if at else ""
    for pattern in (_FIELD_MISSING, _FIELD_UNKNOWN):
        match = pattern.search(detail)
        if match:
            return f"{prefix}.{match.group(1)}" if prefix else match.group(1)
    return prefix


def _explain(tag: str, detail: str) -> str:
    if not tag:
        return f"not a message: expected a msgpack map with a string 'type' schema tag ({detail})"
    if tag not in MESSAGE_TYPES:
        return f"unknown schema or version {tag!r}; known: {sorted(MESSAGE_TYPES)}"
    return detail
