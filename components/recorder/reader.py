"""Our reader of run recordings: sequential, so it also reads a file whose writer was killed.

The high-level MCAP reader refuses a file without a summary section; a sequential read
recovers every complete chunk, which is all a killed recorder leaves.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from bus_schemas import Message as BusMessage
from bus_schemas import decode


class RecordingError(Exception):
    """A file that is not a readable recording at all (not MCAP, empty, unreadable)."""


@dataclass(frozen=True)
class RecordedMessage:
    """One recorded payload and where it came from."""

    topic: str
    schema: str
    log_time_ns: int
    publish_time_ns: int
    sequence: int
    payload: bytes

    def decode(self) -> BusMessage:
        return decode(self.payload, key=self.topic)


@dataclass
class ReadState:
    """What a pass over the file found besides messages."""

    schemas: dict[int, str] = field(default_factory=dict)
    channels: dict[int, tuple[str, str]] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    complete: bool = False
    truncation: str = ""


class McapLog:
    """A recording on disk. Messages are streamed, never all loaded at once."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise RecordingError(f"{self.path}: no such recording")
        if self.path.stat().st_size == 0:
            raise RecordingError(f"{self.path}: empty file (the recorder wrote nothing)")
        self.state = ReadState()
        for _ in self.iter_messages(()):  # one pass to learn channels, metadata, completeness
            pass

    @property
    def metadata(self) -> dict[str, dict[str, str]]:
        return self.state.metadata

    @property
    def truncated(self) -> bool:
        return not self.state.complete

    def run_metadata(self) -> dict[str, str]:
        return self.state.metadata.get("run", {})

    def topics(self) -> dict[str, str]:
        """Topic -> schema tag of every channel (a topic with two schemas lists the last)."""
        return {topic: tag for topic, tag in self.state.channels.values()}

    def iter_messages(self, topics: Iterable[str] | None = None) -> Iterator[RecordedMessage]:
        """Messages in file order, optionally only of some topics."""
        wanted = set(topics) if topics is not None else None
        state = ReadState()
        with open(self.path, "rb") as stream:
            try:
                reader = StreamReader(stream, skip_magic=False)
                for record in reader.records:
                    message = self._absorb(record, state, wanted)
                    if message is not None:
                        yield message
            except (McapError, EOFError, ValueError, OSError, KeyError) as exc:
                state.truncation = f"{type(exc).__name__}: {exc}"
            except Exception as exc:  # zstd/struct errors on a torn final chunk
                state.truncation = f"{type(exc).__name__}: {exc}"
        if not state.schemas and not state.channels and state.truncation:
            raise RecordingError(f"{self.path}: not an MCAP recording ({state.truncation})")
        self.state = state

    def _absorb(
        self, record: object, state: ReadState, wanted: set[str] | None
    ) -> RecordedMessage | None:
        if isinstance(record, Message):
            topic, tag = state.channels[record.channel_id]
            if wanted is not None and topic not in wanted:
                return None  # no copy of payloads nobody asked for (images)
            return RecordedMessage(
                topic,
                tag,
                record.log_time,
                record.publish_time,
                record.sequence,
                bytes(record.data),
            )
        if isinstance(record, Schema):
            state.schemas[record.id] = record.name
        elif isinstance(record, Channel):
            state.channels[record.id] = (record.topic, state.schemas.get(record.schema_id, ""))
        elif isinstance(record, Metadata):
            state.metadata[record.name] = dict(record.metadata)
        elif isinstance(record, Footer):
            state.complete = True
        return None

    def audit(self) -> dict[str, object]:
        """The recorder's own audit (counts, missing), if the file was closed properly."""
        raw = self.state.metadata.get("recorder", {}).get("audit")
        return json.loads(raw) if raw else {}
