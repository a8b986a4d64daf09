"""The MCAP file of a recording, written record by record (the recorder's hot path).

The official `mcap.writer.Writer` costs ≈ 2 µs per message more than this one in Python, even
with a one-write chunk builder (a `Message` object, statistics, a message index written entry by
entry), out of a budget of 10 µs at 100,000 messages/s. This writer appends each message
record to the open chunk with one `struct.pack`, keeps each channel's message index in an
`array`, and writes the rare records (header, schemas, channels, metadata, summary) with
`mcap.records`.
Schemas and channels are written between chunks, before their first message. The layout is
standard MCAP; the official readers are the judge (the recorder's tests read every file back
with them, CRCs checked).

Chunk policy:
- Small messages share a chunk (zstd level 3, CRC-32), closed when it reaches `chunk_size` or
  when `flush` is called (the recorder's time bound).
- A bulk message (`bulk_bytes` or more: a 640x480 image) gets a chunk of its own: the open
  chunk is closed first, so the file order stays the receive order. A reader that does not
  want that channel skips the chunk without decompressing it (the message index after the
  chunk and the summary's chunk index name its one channel, see
  `components.runtime.replay_read`), and the payload is never copied into a chunk buffer.
  It is compressed at zstd level 1 (measured on the sim's camera images: 3 times the speed of
  level 3 for 3 % more bytes) with zstd's own frame checksum (xxHash64, checked by every zstd
  decoder) instead of a CRC-32 of the records, which costs 2-3 times as much.
"""

from __future__ import annotations

import struct
import sys
import zlib
from array import array
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import IO, Final

import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

MAGIC: Final = b"\x89MCAP0\r\n"
# opcode, record length, channel id, sequence, log time, publish time
_MESSAGE: Final = struct.Struct("<BQHIQQ")
_MESSAGE_BODY: Final = _MESSAGE.size - 9
# opcode, record length, start, end, uncompressed size, uncompressed crc
_CHUNK_HEAD: Final = struct.Struct("<BQQQQI")
_INDEX_HEAD: Final = struct.Struct("<BQHI")  # opcode, record length, channel id, records length
_LITTLE_ENDIAN: Final = sys.byteorder == "little"
BULK_ZSTD_LEVEL: Final = 1


@dataclass
class _Chunk:
    """The records of the chunk being built: message records and one index per channel."""

    data: bytearray = field(default_factory=bytearray)
    # channel id -> flat (log time, offset of the record in `data`) pairs
    index: dict[int, array[int]] = field(default_factory=dict)
    start_ns: int = 0
    end_ns: int = 0


class McapFile:
    """An MCAP file with chunked, compressed messages and a full summary (on `finish`)."""

    def __init__(
        self,
        stream: IO[bytes],
        *,
        profile: str,
        library: str,
        chunk_size: int,
        compression: str,
        bulk_bytes: int = 64 * 1024,
    ) -> None:
        """`compression`: "zstd", "lz4" or "" (none), as MCAP names them."""
        if compression not in ("zstd", "lz4", ""):
            raise ValueError(f"unknown chunk compression {compression!r}")
        self._stream = stream
        self._offset = 0  # of the next byte written (tell() on a buffered file is a syscall)
        self._chunk_size = chunk_size
        self._bulk_bytes = bulk_bytes
        self._compression = compression
        self._zstd = zstandard.ZstdCompressor(level=3)
        self._zstd_bulk = zstandard.ZstdCompressor(level=BULK_ZSTD_LEVEL, write_checksum=True)
        self._chunk = _Chunk()
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._stats = Statistics(
            message_count=0,
            schema_count=0,
            channel_count=0,
            attachment_count=0,
            metadata_count=0,
            chunk_count=0,
            message_start_time=0,
            message_end_time=0,
            channel_message_counts={},
        )
        self._put(MAGIC)
        self._write_record(Header(profile=profile, library=library))

    def _put(self, data: bytes | bytearray) -> None:
        self._stream.write(data)
        self._offset += len(data)

    def _write_record(self, record: Header | Schema | Channel | Metadata | DataEnd) -> int:
        """Write one record; returns its length."""
        builder = RecordBuilder()
        record.write(builder)
        data = builder.end()
        self._put(data)
        return len(data)

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """A new schema (written at once, outside any chunk); returns its id."""
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._write_record(schema)
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        """A new channel (written at once, before any message of it); returns its id."""
        channel = Channel(id=len(self._channels) + 1, topic=topic,
                          message_encoding=message_encoding, schema_id=schema_id,
                          metadata={})  # fmt: skip
        self._channels.append(channel)
        self._write_record(channel)
        return channel.id

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """A metadata record, between chunks (the open chunk is closed first)."""
        self.close_chunk()
        offset = self._offset
        length = self._write_record(Metadata(name=name, metadata=dict(data)))
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=length, name=name))

    def add_message(
        self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int
    ) -> None:
        """Append one message to the open chunk (a bulk one gets a chunk of its own)."""
        size = len(data)
        if size >= self._bulk_bytes:
            self.close_chunk()
            self._write_bulk(channel_id, log_time, data, publish_time, sequence)
            return
        chunk = self._chunk
        buffer = chunk.data
        index = chunk.index.get(channel_id)
        if index is None:  # (always so for the first message of a chunk)
            index = chunk.index[channel_id] = array("Q")
            if not buffer:
                chunk.start_ns = chunk.end_ns = log_time
        index.append(log_time)
        index.append(len(buffer))
        buffer += _MESSAGE.pack(Opcode.MESSAGE, _MESSAGE_BODY + size, channel_id, sequence,
                                log_time, publish_time)  # fmt: skip
        buffer += data
        if log_time > chunk.end_ns:
            chunk.end_ns = log_time
        elif log_time < chunk.start_ns:
            chunk.start_ns = log_time
        if len(buffer) >= self._chunk_size:
            self.close_chunk()

    def close_chunk(self) -> None:
        """Write the open chunk and its message indexes (nothing if it is empty)."""
        chunk = self._chunk
        if not chunk.data:
            return
        self._chunk = _Chunk()
        records = chunk.data
        name, compressed = self._compress(records)
        self._write_chunk(chunk, name, (compressed,), len(records), zlib.crc32(records))

    def _write_bulk(
        self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int
    ) -> None:
        """One message in a chunk of its own, compressed without joining header and payload."""
        head = _MESSAGE.pack(Opcode.MESSAGE, _MESSAGE_BODY + len(data), channel_id, sequence,
                             log_time, publish_time)  # fmt: skip
        chunk = _Chunk(index={channel_id: array("Q", (log_time, 0))}, start_ns=log_time,
                       end_ns=log_time)  # fmt: skip
        size = len(head) + len(data)
        if self._compression == "zstd":
            zstd = self._zstd_bulk.compressobj(size=size)
            parts = (zstd.compress(head), zstd.compress(data), zstd.flush())
            self._write_chunk(chunk, "zstd", parts, size, 0)  # zstd's checksum instead
            return
        name, compressed = self._compress(head + data)
        crc = zlib.crc32(data, zlib.crc32(head))
        self._write_chunk(chunk, name, (compressed,), size, crc)

    def _compress(self, records: bytes | bytearray) -> tuple[str, bytes | bytearray]:
        if self._compression == "zstd":
            return "zstd", self._zstd.compress(records)
        if self._compression == "lz4":
            import lz4.frame  # only for files asked to be lz4

            return "lz4", lz4.frame.compress(records)
        return "", records

    def _write_chunk(self, chunk: _Chunk, compression: str, parts: tuple[bytes | bytearray, ...],
                     uncompressed_size: int, crc: int) -> None:  # fmt: skip
        """The chunk record, then one message index record per channel, then bookkeeping."""
        name = compression.encode()
        compressed_size = sum(len(p) for p in parts)
        start = self._offset
        length = 8 + 8 + 8 + 4 + 4 + len(name) + 8 + compressed_size
        self._put(_CHUNK_HEAD.pack(Opcode.CHUNK, length, chunk.start_ns, chunk.end_ns,
                                   uncompressed_size, crc))  # fmt: skip
        self._put(struct.pack("<I", len(name)) + name + struct.pack("<Q", compressed_size))
        for part in parts:
            self._put(part)
        index_start = self._offset
        offsets: dict[int, int] = {}
        counts = self._stats.channel_message_counts
        for channel_id, pairs in chunk.index.items():
            offsets[channel_id] = self._offset
            self._put(_message_index(channel_id, pairs))
            counts[channel_id] = counts.get(channel_id, 0) + len(pairs) // 2
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=chunk.start_ns, message_end_time=chunk.end_ns,
            chunk_start_offset=start, chunk_length=index_start - start,
            message_index_offsets=offsets, message_index_length=self._offset - index_start,
            compression=compression, compressed_size=compressed_size,
            uncompressed_size=uncompressed_size,
        ))  # fmt: skip
        self._count_chunk(chunk)

    def _count_chunk(self, chunk: _Chunk) -> None:
        stats = self._stats
        n = sum(len(pairs) for pairs in chunk.index.values()) // 2
        if stats.message_count == 0:
            stats.message_start_time, stats.message_end_time = chunk.start_ns, chunk.end_ns
        else:
            stats.message_start_time = min(stats.message_start_time, chunk.start_ns)
            stats.message_end_time = max(stats.message_end_time, chunk.end_ns)
        stats.message_count += n
        stats.chunk_count += 1

    def flush(self) -> None:
        """Close the open chunk and hand everything written so far to the OS."""
        self.close_chunk()
        self._stream.flush()

    def finish(self) -> None:
        """Close the data section and write the summary and footer (the stream stays open)."""
        self.close_chunk()
        self._write_record(DataEnd(data_section_crc=0))
        summary_start = self._offset
        builder = RecordBuilder()
        offsets: list[SummaryOffset] = []
        self._stats.schema_count = len(self._schemas)
        self._stats.channel_count = len(self._channels)
        self._stats.metadata_count = len(self._metadata_indexes)
        groups: list[tuple[Opcode, list]] = [  # type: ignore[type-arg]
            (Opcode.SCHEMA, self._schemas),
            (Opcode.CHANNEL, self._channels),
            (Opcode.STATISTICS, [self._stats]),
            (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.METADATA_INDEX, self._metadata_indexes),
        ]
        for opcode, records in groups:
            group_start = builder.count
            for record in records:
                record.write(builder)
            offsets.append(SummaryOffset(group_opcode=opcode,
                                         group_start=summary_start + group_start,
                                         group_length=builder.count - group_start))  # fmt: skip
        offset_start = summary_start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = builder.end()
        footer_head = struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, offset_start)
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self._put(summary)
        footer = RecordBuilder()
        Footer(summary_start=summary_start, summary_offset_start=offset_start,
               summary_crc=crc).write(footer)  # fmt: skip
        self._put(footer.end())
        self._put(MAGIC)


def _message_index(channel_id: int, pairs: array[int]) -> bytes:
    """A message index record: (log time, offset) pairs, little-endian u64."""
    if not _LITTLE_ENDIAN:
        pairs = array("Q", pairs)
        pairs.byteswap()
    body = pairs.tobytes()
    return _INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 2 + 4 + len(body), channel_id, len(body)) + body
