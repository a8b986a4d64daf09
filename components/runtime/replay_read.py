"""A fast filtered pass over a complete recording, for replay.

Replaying one component needs a few of the run's keys, but the MCAP library parses every record
of every chunk in Python (≈ 30 µs per tick of a full deburring run, as much as the replay's own
work). This reader walks the file with `struct.unpack_from`: chunks are decompressed, each
record's header is read, and only the messages of the wanted channels are unpacked. Messages
come out in file order, exactly as `McapLog.iter_messages` gives them.

A chunk that holds none of the wanted channels is skipped unread: the summary's chunk indexes
say which channels each chunk holds. The recorder writes each image in a chunk of its own
(`components.recorder.mcap_file`), so a replay of the controller decompresses no image (that
was ≈ 100 µs per tick of a 640×480 run). In older recordings every chunk holds a slice of
every key, so every chunk is read, as before. A reader thread decompressing ahead was measured
here and made the replay slower (GIL hand-offs), so there is none. It is used only for files
whose writer closed them (footer present); a truncated file goes through
`McapLog.iter_messages`, which recovers what a killed recorder left.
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
_MESSAGE = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_CHUNK = struct.Struct("<QQQI")  # start, end, uncompressed size, uncompressed crc
_FOOTER = struct.Struct("<BQQQI")  # opcode, length, summary start, summary offset start, crc
_CHUNK_INDEX = struct.Struct("<QQQQI")  # start, end, chunk offset, chunk length, map length
_INDEX_ENTRY = struct.Struct("<HQ")  # channel id, message index offset


def iter_wanted(log: McapLog, topics: Iterable[str] | None) -> Iterator[RecordedMessage]:
    """The messages of `topics` (None: all) in file order; the fast path when possible."""
    if topics is None or not log.state.complete:
        yield from log.iter_messages(topics)
        return
    wanted = set(topics)
    channels = {cid: (t, tag) for cid, (t, tag) in log.state.channels.items() if t in wanted}
    with open(log.path, "rb") as stream:
        if stream.read(len(_MAGIC)) != _MAGIC:
            raise ReplayError(f"{log.path}: not an MCAP file (bad magic)")
        skip = _chunks_without(stream, set(channels))
        stream.seek(len(_MAGIC))
        for data in _record_runs(stream, skip, str(log.path)):
            yield from _messages(data, channels)


def _record_runs(stream: BinaryIO, skip: frozenset[int], where: str) -> Iterator[bytes]:
    """Runs of records: each chunk's content, decompressed, and top-level messages; the chunks
    starting at an offset in `skip` are passed over."""
    decompressor = zstandard.ZstdDecompressor()
    offset = len(_MAGIC)
    while True:
        head = stream.read(_RECORD.size)
        if len(head) < _RECORD.size:
            return
        opcode, length = _RECORD.unpack(head)
        if opcode in (_OP_DATA_END, _OP_FOOTER):
            return
        if opcode == _OP_CHUNK and offset not in skip:
            yield _chunk_records(stream.read(length), decompressor, where)
        elif opcode == _OP_MESSAGE:
            yield head + stream.read(length)
        else:
            stream.seek(length, 1)
        offset += _RECORD.size + length


def _chunks_without(stream: BinaryIO, channels: set[int]) -> frozenset[int]:
    """Offsets of the chunks that hold none of `channels`, from the summary's chunk indexes
    (none for a file without them, or whose chunk indexes do not list channels)."""
    skip: set[int] = set()
    for record in _summary_chunk_indexes(stream):
        _, _, chunk_offset, _, map_length = _CHUNK_INDEX.unpack_from(record, 0)
        held = {
            _INDEX_ENTRY.unpack_from(record, pos)[0]
            for pos in range(_CHUNK_INDEX.size, _CHUNK_INDEX.size + map_length, _INDEX_ENTRY.size)
        }
        if held and not held & channels:
            skip.add(chunk_offset)
    return frozenset(skip)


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


def _messages(data: bytes, channels: dict[int, tuple[str, str]]) -> Iterator[RecordedMessage]:
    """The wanted messages among a run of records (a chunk's content)."""
    pos, end = 0, len(data)
    unpack_record, unpack_message = _RECORD.unpack_from, _MESSAGE.unpack_from
    new = object.__new__
    while pos < end:
        opcode, length = unpack_record(data, pos)
        body = pos + _RECORD.size
        pos = body + length
        if opcode != _OP_MESSAGE:
            continue
        cid = data[body] | (data[body + 1] << 8)
        channel = channels.get(cid)
        if channel is None:
            continue
        _, sequence, log_time, publish_time = unpack_message(data, body)
        # The frozen dataclass's __init__ (six object.__setattr__) costs 3-4 times this.
        message = new(RecordedMessage)
        message.__dict__.update(topic=channel[0], schema=channel[1], log_time_ns=log_time,
                                publish_time_ns=publish_time, sequence=sequence,
                                payload=data[body + _MESSAGE.size : pos])  # fmt: skip
        yield message
