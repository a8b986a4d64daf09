"""The run's MCAP file: one channel per key, msgpack messages, JSON Schemas, time-bound chunks.

`log_time` is the receive time (the only wall-clock field), `publish_time` the header's
simulation stamp, `sequence` the header's seq. Chunks are closed and flushed to the OS at
least every `flush_interval_s`, so a recorder killed with SIGKILL loses at most that much and
the file stays readable by a sequential reader (see `components.recorder.reader`). A bulk
payload (an image) is a chunk of its own, so that readers of the other keys skip it
(`components.recorder.mcap_file`).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import IO

import msgspec

from bus_schemas import Header, json_schema
from components.recorder.mcap_file import McapFile
from components.recorder.sequence_audit import SequenceAudit

PROFILE = "mm-msgpack"


class _Peek(msgspec.Struct):
    """Just the tag and header of a payload (msgspec skips the other fields cheaply)."""

    type: str
    header: Header


_PEEK = msgspec.msgpack.Decoder(_Peek)


def _has_schema(tag: str) -> bool:
    try:
        json_schema(tag)
    except KeyError:
        return False
    return True


class RecordingWriter:
    """Writes raw payloads of a run to an MCAP file."""

    def __init__(
        self,
        path: Path,
        *,
        metadata: Mapping[str, str],
        flush_interval_s: float = 0.1,
        chunk_size: int = 8 * 1024 * 1024,
        compression: str = "zstd",
    ) -> None:
        self._file: IO[bytes] = open(path, "wb")
        self._writer = McapFile(
            self._file,
            profile=PROFILE,
            library="mobile-manip recorder",
            chunk_size=chunk_size,
            compression="" if compression == "none" else compression,
        )
        self._writer.add_metadata("run", dict(metadata))
        self._schemas: dict[str, int] = {}
        self._channels: dict[tuple[str, str], int] = {}
        self._flush_interval_s = flush_interval_s
        self._last_flush = time.monotonic()
        self.audit = SequenceAudit()
        self.undecodable = 0

    def _channel(self, topic: str, tag: str) -> int:
        """The channel of (topic, tag as received), registered on first use; a tag without a
        known schema is recorded as schema-less."""
        known = tag if not tag or tag in self._schemas or _has_schema(tag) else ""
        channel = self._channels.get((topic, known))
        if channel is None:
            schema = self._schemas.get(known)
            if schema is None:
                data = json_schema(known) if known else b""
                schema = self._writer.register_schema(known or "unknown", "jsonschema", data)
                self._schemas[known] = schema
            channel = self._writer.register_channel(topic, "msgpack", schema)
            self._channels[(topic, known)] = channel
        self._channels[(topic, tag)] = channel
        return channel

    def write(self, topic: str, payload: bytes, log_time_ns: int) -> None:
        """Record one payload as received (even an invalid one: it is evidence)."""
        try:
            peek = _PEEK.decode(payload)
            header = peek.header
            tag, stamp, seq = peek.type, header.stamp_ns, header.seq
            self.audit.observe(topic, header.source, seq)
        except (msgspec.DecodeError, msgspec.ValidationError, UnicodeDecodeError, KeyError):
            tag, stamp, seq = "", 0, 0
            self.undecodable += 1
        channel = self._channels.get((topic, tag))
        if channel is None:
            channel = self._channel(topic, tag)
        self._writer.add_message(channel, log_time_ns, payload, stamp, seq & 0xFFFFFFFF)

    def write_received(self, topic: str, payload: bytes) -> None:
        """Record one payload received now (the log time is the receive time)."""
        self.write(topic, payload, time.time_ns())

    def maybe_flush(self) -> None:
        """Close the current chunk if the time bound is reached."""
        now = time.monotonic()
        if now - self._last_flush >= self._flush_interval_s:
            self._writer.flush()
            self._last_flush = now

    def close(self, extra_metadata: Mapping[str, str] | None = None) -> None:
        """Write the summary section and close the file."""
        if extra_metadata:
            self._writer.add_metadata("recorder", dict(extra_metadata))
        self._writer.finish()
        self._file.close()
