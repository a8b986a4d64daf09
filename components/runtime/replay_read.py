"""A fast filtered pass over a complete recording, for replay.

Replaying one component needs a few of the run's keys, but the MCAP library parses every record
of every chunk in Python (≈ 30 µs per tick of a full deburring run, as much as the replay's own
work). This reader walks the file with `struct.unpack_from`: chunks are decompressed, each
record's header is read, and only the messages of the wanted channels are unpacked. Messages
come out in file order, exactly as `McapLog.iter_messages` gives them.

A chunk that holds none of the wanted channels is skipped unread: the summary's chunk indexes
say where each chunk lies and which channels it holds (the records between two chunks, mostly
message indexes, are read at once and walked in memory). The recorder writes each image in a
chunk of its own (`components.recorder.mcap_file`), so a replay of the controller
decompresses no image (that was ≈ 100 µs per tick of a 640×480 run). In older recordings
every chunk holds a slice of every key, so every chunk is read, as before. A reader thread
decompressing ahead was measured here and made the replay slower (GIL hand-offs), so there
is none. It is used only for files whose writer closed them (footer present); a truncated
file goes through `McapLog.iter_messages`, which recovers what a killed recorder left.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Iterator
from typing import BinaryIO

import zstandard

from components.recorder.reader import McapLog, RecordedMessage
from components.runtime.replay_config import ReplayError

_MAGIC = b"\x89MCAP0\r\n"
_OP_MESSAGE, _OP_CHUNK, _OP_DATA_END, _OP_FOOTER = 0x05, 0x06, 0x0F, 0x02
_OP_CHUNK_INDEX = 0x08
_RECORD = struct.Struct("<BQ")
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, length, channel id, seq, log, publish time
_CHUNK = struct.Struct("<QQQI")  # start, end, uncompressed size, uncompressed crc
_FOOTER = struct.Struct("<BQQQI")  # opcode, length, summary start, summary offset start, crc
_CHUNK_INDEX = struct.Struct("<QQQQI")  # start, end, chunk offset, chunk length, map length
_INDEX_ENTRY = struct.Struct("<HQ")  # channel id, message index offset


# A recorded message on the replay's hot path: RecordedMessage's fields in its order, as a
# plain tuple (building a frozen dataclass per message cost more than parsing it)
Record = tuple[str, str, int, int, int, bytes]  # topic, schema, log, publish time, seq, payload


def iter_wanted(log: McapLog, topics: Iterable[str] | None) -> Iterator[RecordedMessage]:
    """The messages of `topics` (None: all) in file order; the fast path when possible."""
    if topics is None or not log.state.complete:
        yield from log.iter_messages(topics)
        return
    for run in wanted_runs(log, topics):
        for record in run:
            yield RecordedMessage(*record)


def wanted_runs(log: McapLog, topics: Iterable[str]) -> Iterator[list[Record]]:
    """The messages of `topics` in file order, a run per chunk (the replay takes in a run,
    then runs the steps it completed: a chunk's few steps keep that work in the CPU caches,
    where runs of 50 steps measured slower)."""
    if not log.state.complete:
        yield from _runs_of(log.iter_messages(topics))
        return
    wanted = set(topics)
    channels = {cid: (t, tag) for cid, (t, tag) in log.state.channels.items() if t in wanted}
    with open(log.path, "rb") as stream:
        if stream.read(len(_MAGIC)) != _MAGIC:
            raise ReplayError(f"{log.path}: not an MCAP file (bad magic)")
        chunks = _indexed_chunks(stream, set(channels))
        for data in _record_runs(stream, chunks, str(log.path)):
            run = _messages(data, channels)
            if run:
                yield run


def _runs_of(
    messages: Iterator[RecordedMessage], most: int = 32, most_bytes: int = 1 << 20
) -> Iterator[list[Record]]:
    """`wanted_runs` of messages read otherwise (a truncated file): runs of about a chunk's."""
    run: list[Record] = []
    size = 0
    for m in messages:
        run.append(as_record(m))
        size += len(m.payload)
        if len(run) >= most or size >= most_bytes:
            yield run
            run, size = [], 0
    if run:
        yield run


def as_record(m: RecordedMessage) -> Record:
    return (m.topic, m.schema, m.log_time_ns, m.publish_time_ns, m.sequence, m.payload)


def _record_runs(stream: BinaryIO, chunks: list[_IndexedChunk], where: str) -> Iterator[bytes]:
    """Runs of records: the content of each wanted chunk, decompressed, and top-level messages.

    With the summary's chunk indexes, the records between two chunks (their message indexes,
    and whatever else lies there) are read at once and walked in memory, and an unwanted
    chunk is not read at all; after the last indexed chunk (or without indexes), records are
    read one by one up to the end of the data section.
    """
    decompressor = zstandard.ZstdDecompressor()
    offset = len(_MAGIC)
    for start, length, wanted in chunks:
        if start < offset:
            raise ReplayError(f"{where}: the summary's chunk indexes overlap (at {start})")
        if start > offset:
            stream.seek(offset)
            yield from _records_between(stream.read(start - offset), decompressor, where)
        if wanted:
            stream.seek(start)
            record = stream.read(length)
            if _RECORD.unpack_from(record, 0) != (_OP_CHUNK, length - _RECORD.size):
                raise ReplayError(f"{where}: no chunk at {start}, where the summary has one")
            yield _chunk_records(record[_RECORD.size :], decompressor, where)
        offset = start + length
    stream.seek(offset)
    yield from _records_to_end(stream, decompressor, where)


def _records_between(
    data: bytes, decompressor: zstandard.ZstdDecompressor, where: str
) -> Iterator[bytes]:
    """The runs of records among `data`, a whole number of records between two chunks."""
    pos = 0
    while pos < len(data):
        opcode, length = _RECORD.unpack_from(data, pos)
        body = pos + _RECORD.size
        if body + length > len(data):
            raise ReplayError(f"{where}: a record overlaps a chunk of the summary's indexes")
        if opcode == _OP_CHUNK:  # one the summary does not list
            yield _chunk_records(data[body : body + length], decompressor, where)
        elif opcode == _OP_MESSAGE:
            yield data[pos : body + length]
        pos = body + length


def _records_to_end(
    stream: BinaryIO, decompressor: zstandard.ZstdDecompressor, where: str
) -> Iterator[bytes]:
    """The runs of records from the stream's position to the end of the data section."""
    while True:
        head = stream.read(_RECORD.size)
        if len(head) < _RECORD.size:
            return
        opcode, length = _RECORD.unpack(head)
        if opcode in (_OP_DATA_END, _OP_FOOTER):
            return
        if opcode == _OP_CHUNK:
            yield _chunk_records(stream.read(length), decompressor, where)
        elif opcode == _OP_MESSAGE:
            yield head + stream.read(length)
        else:
            stream.seek(length, 1)


# (offset, length of the record, whether it holds a wanted channel) of a chunk of the summary
_IndexedChunk = tuple[int, int, bool]


def _indexed_chunks(stream: BinaryIO, channels: set[int]) -> list[_IndexedChunk]:
    """The chunks of the summary's chunk indexes in file order, each marked wanted unless its
    index lists channels and none of `channels` (empty for a file without chunk indexes)."""
    chunks: list[_IndexedChunk] = []
    for record in _summary_chunk_indexes(stream):
        _, _, chunk_offset, chunk_length, map_length = _CHUNK_INDEX.unpack_from(record, 0)
        held = {
            _INDEX_ENTRY.unpack_from(record, pos)[0]
            for pos in range(_CHUNK_INDEX.size, _CHUNK_INDEX.size + map_length, _INDEX_ENTRY.size)
        }
        chunks.append((chunk_offset, chunk_length, not held or bool(held & channels)))
    return sorted(chunks)


def _summary_chunk_indexes(stream: BinaryIO) -> Iterator[bytes]:
    """The bodies of the summary's chunk index records (nothing if there is no summary)."""
    footer_at = stream.seek(0, 2) - _FOOTER.size - len(_MAGIC)
    if footer_at < len(_MAGIC):
        return
    stream.seek(footer_at)
    tail = stream.read()
    opcode, _, summary_start, offsets_start, _ = _FOOTER.unpack_from(tail, 0)
    if opcode != _OP_FOOTER or tail[_FOOTER.size :] != _MAGIC or summary_start == 0:
        return
    stream.seek(summary_start)
    summary = stream.read((offsets_start or footer_at) - summary_start)
    pos = 0
    while pos + _RECORD.size <= len(summary):
        opcode, length = _RECORD.unpack_from(summary, pos)
        body = pos + _RECORD.size
        if opcode == _OP_CHUNK_INDEX:
            yield summary[body : body + length]
        pos = body + length


def _chunk_records(body: bytes, decompressor: zstandard.ZstdDecompressor, where: str) -> bytes:
    """The uncompressed records of a chunk record's body."""
    _, _, size, _ = _CHUNK.unpack_from(body, 0)
    pos = _CHUNK.size
    (name_len,) = struct.unpack_from("<I", body, pos)
    compression = body[pos + 4 : pos + 4 + name_len].decode()
    pos += 4 + name_len
    (data_len,) = struct.unpack_from("<Q", body, pos)
    data = memoryview(body)[pos + 8 : pos + 8 + data_len]
    if compression == "zstd":
        return decompressor.decompress(data, max_output_size=size)
    if compression == "":
        return bytes(data)
    raise ReplayError(f"{where}: chunk compression {compression!r} is not supported here")


def _messages(data: bytes, channels: dict[int, tuple[str, str]]) -> list[Record]:
    """The wanted messages among a run of records (a chunk's content)."""
    out: list[Record] = []
    append, unpack_head = out.append, _MESSAGE_HEAD.unpack_from
    pos, end, size = 0, len(data), _MESSAGE_HEAD.size
    while pos < end:
        if pos + size > end:  # too short for a message's header: the chunk's last record
            opcode, length = _RECORD.unpack_from(data, pos)
            if opcode == _OP_MESSAGE:
                unpack_head(data, pos)  # raises struct.error: a cut message
            pos += _RECORD.size + length
            continue
        # one unpack for any record: a message's whole header (garbage for other records)
        opcode, length, cid, sequence, log_time, publish_time = unpack_head(data, pos)
        start, pos = pos, pos + _RECORD.size + length
        if opcode == _OP_MESSAGE:
            channel = channels.get(cid)
            if channel is not None:
                topic, schema = channel
                append((topic, schema, log_time, publish_time, sequence, data[start + size : pos]))
    return out
