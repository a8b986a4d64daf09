"""A fast filtered pass over a complete recording, for replay.

Replaying one component needs a few of the run's keys, but the MCAP library parses every record
of every chunk in Python (≈ 30 µs per tick of a full deburring run, as much as the replay's own
work). This reader walks the file with `struct.unpack_from`: chunks are decompressed, each
record's header is read, and only the messages of the wanted channels are unpacked. Message
indexes and the summary are skipped. Messages come out in file order, exactly as
`McapLog.iter_messages` gives them.

Decompression is what remains: every chunk holds a slice of every key, images included, so a
full run's chunks are all decompressed (≈ 145 µs per tick of a 640×480 run). A reader thread
decompressing ahead was measured here and made the replay slower (GIL hand-offs), so there is
none. It is used only for files whose writer closed them (footer present); a truncated file goes
through `McapLog.iter_messages`, which recovers what a killed recorder left.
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
_RECORD = struct.Struct("<BQ")
_MESSAGE = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_CHUNK = struct.Struct("<QQQI")  # start, end, uncompressed size, uncompressed crc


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
        yield from _top_level(stream, channels, str(log.path))


def _top_level(
    stream: BinaryIO, channels: dict[int, tuple[str, str]], where: str
) -> Iterator[RecordedMessage]:
    for data in _record_runs(stream, where):
        yield from _messages(data, channels)


def _record_runs(stream: BinaryIO, where: str) -> Iterator[bytes]:
    """Runs of records: each chunk's content, decompressed, and top-level messages."""
    decompressor = zstandard.ZstdDecompressor()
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


def _chunk_records(body: bytes, decompressor: zstandard.ZstdDecompressor, where: str) -> bytes:
    """The uncompressed records of a chunk record's body."""
    _, _, size, _ = _CHUNK.unpack_from(body, 0)
    pos = _CHUNK.size
    (name_len,) = struct.unpack_from("<I", body, pos)
    compression = body[pos + 4 : pos + 4 + name_len].decode()
    pos += 4 + name_len
    (data_len,) = struct.unpack_from("<Q", body, pos)
    data = body[pos + 8 : pos + 8 + data_len]
    if compression == "zstd":
        return decompressor.decompress(data, max_output_size=size)
    if compression == "":
        return data
    raise ReplayError(f"{where}: chunk compression {compression!r} is not supported here")


def _messages(data: bytes, channels: dict[int, tuple[str, str]]) -> Iterator[RecordedMessage]:
    """The wanted messages among a run of records (a chunk's content)."""
    pos, end = 0, len(data)
    unpack_record, unpack_message = _RECORD.unpack_from, _MESSAGE.unpack_from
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
        payload = data[body + _MESSAGE.size : pos]
        yield RecordedMessage(channel[0], channel[1], log_time, publish_time, sequence, payload)
