"""The replay's output file: the recording with the swapped component's outputs replaced.

Same layout as the recorder's (one channel per (key, schema), msgpack messages, JSON Schemas,
the recording's metadata records), plus a ``replay`` metadata record saying what was swapped.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO

from mcap.writer import CompressionType, Writer

from bus_schemas import json_schema
from components.recorder.mcap_writer import PROFILE
from components.recorder.reader import RecordedMessage
from components.runtime.replay_compare import NewOutput


def _schema_data(tag: str) -> bytes:
    try:
        return json_schema(tag)
    except KeyError:  # a schema this code does not know (or an undecodable payload)
        return b""


class ReplayWriter:
    """Writes payloads with explicit times and seqs (copied or replayed) to a new MCAP file."""

    def __init__(
        self,
        path: Path,
        metadata: Mapping[str, Mapping[str, str]],
        *,
        chunk_size: int = 1024 * 1024,
        compression: str = "zstd",
    ) -> None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[bytes] = open(path, "wb")
        kind = {"zstd": CompressionType.ZSTD, "none": CompressionType.NONE}[compression]
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=kind)
        self._writer.start(profile=PROFILE, library="mobile-manip replay")
        for name, record in metadata.items():
            self._writer.add_metadata(name, dict(record))
        self._schemas: dict[str, int] = {}
        self._channels: dict[tuple[str, str], int] = {}
        self.written = 0

    def _channel(self, topic: str, tag: str) -> int:
        channel = self._channels.get((topic, tag))
        if channel is None:
            schema = self._schemas.get(tag)
            if schema is None:
                schema = self._writer.register_schema(
                    tag or "unknown", "jsonschema", _schema_data(tag)
                )
                self._schemas[tag] = schema
            channel = self._writer.register_channel(topic, "msgpack", schema)
            self._channels[(topic, tag)] = channel
        return channel

    def write(
        self,
        topic: str,
        tag: str,
        payload: bytes,
        *,
        log_time_ns: int,
        publish_time_ns: int,
        sequence: int,
    ) -> None:
        """Write one message on the channel of (topic, schema tag)."""
        channel = self._channel(topic, tag)
        self._writer.add_message(
            channel, log_time_ns, payload, publish_time_ns, sequence & 0xFFFFFFFF
        )
        self.written += 1

    def copy(self, m: RecordedMessage) -> None:
        """Write a recorded message as it is."""
        tag = m.schema if m.schema != "unknown" else ""
        self.write(m.topic, tag, m.payload, log_time_ns=m.log_time_ns,
                   publish_time_ns=m.publish_time_ns, sequence=m.sequence)  # fmt: skip

    def write_outputs(self, log_time_ns: int, outputs: Sequence[NewOutput]) -> None:
        """Write a replayed step's outputs, at the log time of its recorded trace."""
        for out in outputs:
            self.write(out.topic, out.tag, out.payload, log_time_ns=log_time_ns,
                       publish_time_ns=out.stamp_ns, sequence=out.seq)  # fmt: skip

    def close(self, replay_metadata: Mapping[str, str] | None = None) -> None:
        """Add the ``replay`` metadata record, write the summary and close the file."""
        if replay_metadata:
            self._writer.add_metadata("replay", dict(replay_metadata))
        self._writer.finish()
        self._file.close()
