"""The run's MCAP file: one channel per key, msgpack messages, JSON Schemas, time-bound chunks.

`log_time` is the receive time (the only wall-clock field), `publish_time` the header's
simulation stamp, `sequence` the header's seq. Chunks are closed and flushed to the OS at
least every `flush_interval_s`, so a recorder killed with SIGKILL loses at most that much and
the file stays readable by a sequential reader (see `components.recorder.reader`).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import IO

import msgspec
from mcap.writer import CompressionType, Writer

from bus_schemas import Header, json_schema
from components.recorder.fast_chunk import install_fast_chunk_builder
from components.recorder.sequence_audit import SequenceAudit

PROFILE = "mm-msgpack"


class _Peek(msgspec.Struct):
    """Just the tag and header of a payload (msgspec skips the other fields cheaply)."""

    type: str
    header: Header


_PEEK = msgspec.msgpack.Decoder(_Peek)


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
        kind = {
            "zstd": CompressionType.ZSTD,
            "lz4": CompressionType.LZ4,
            "none": CompressionType.NONE,
        }
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=kind[compression])
        install_fast_chunk_builder(self._writer)
        self._writer.start(profile=PROFILE, library="mobile-manip recorder")
        self._writer.add_metadata("run", dict(metadata))
        self._schemas: dict[str, int] = {}
        self._channels: dict[tuple[str, str], int] = {}
        self._flush_interval_s = flush_interval_s
        self._last_flush = time.monotonic()
        self.audit = SequenceAudit()
        self.undecodable = 0

    def _channel(self, topic: str, tag: str) -> int:
        channel = self._channels.get((topic, tag))
        if channel is None:
            schema = self._schemas.get(tag)
            if schema is None:
                data = json_schema(tag) if tag else b""
                schema = self._writer.register_schema(tag or "unknown", "jsonschema", data)
                self._schemas[tag] = schema
            channel = self._writer.register_channel(topic, "msgpack", schema)
            self._channels[(topic, tag)] = channel
        return channel

    def write(self, topic: str, payload: bytes, log_time_ns: int) -> None:
        """Record one payload as received (even an invalid one: it is evidence)."""
        try:
            peek = _PEEK.decode(payload)
            tag, stamp, seq = peek.type, peek.header.stamp_ns, peek.header.seq
            self.audit.observe(topic, peek.header.source, seq)
        except (msgspec.DecodeError, msgspec.ValidationError, UnicodeDecodeError, KeyError):
            tag, stamp, seq = "", 0, 0
            self.undecodable += 1
        if tag and tag not in self._schemas:
            try:
                json_schema(tag)
            except KeyError:
                tag = ""
        channel = self._channel(topic, tag)
        self._writer.add_message(channel, log_time_ns, payload, stamp, seq & 0xFFFFFFFF)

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
