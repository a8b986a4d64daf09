"""The replay's fast reader gives exactly the messages the sequential reader gives, in file
order, whatever lies between the chunks (message indexes, metadata, attachments, top-level
messages) and with or without the summary's chunk indexes."""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap.writer import CompressionType, IndexType, Writer

from components.recorder.reader import McapLog
from components.runtime import replay_read

TOPICS = ("a", "b", "c")


def _write(path: Path, top_level_every: int, use_chunking: bool, index_types: IndexType) -> Path:
    """90 messages on three topics in chunks of a few messages, with metadata and attachments
    between chunks; every `top_level_every`-th message (0: none) outside any chunk, once the
    first chunk has given the channels."""
    with open(path, "wb") as stream:
        writer = Writer(stream, chunk_size=300, compression=CompressionType.ZSTD,
                        use_chunking=use_chunking, index_types=index_types)  # fmt: skip
        writer.start(profile="", library="test")
        schema = writer.register_schema("s", "jsonschema", b"{}")
        channels = [writer.register_channel(t, "msgpack", schema) for t in TOPICS]
        for i in range(90):
            top_level = top_level_every and i % top_level_every == top_level_every - 1
            # the library puts every message in a chunk when chunking: set its chunk aside
            builder = writer._Writer__chunk_builder  # pyright: ignore[reportAttributeAccessIssue]
            if top_level:
                writer.flush()
                writer._Writer__chunk_builder = None  # pyright: ignore[reportAttributeAccessIssue]
            writer.add_message(channels[i % 3], i, bytes([i]) * (10 + i), i, sequence=i)
            writer._Writer__chunk_builder = builder  # pyright: ignore[reportAttributeAccessIssue]
            if i % 20 == 19:
                writer.flush()
                writer.add_metadata(f"m{i}", {"i": str(i)})
                writer.add_attachment(i, i, f"x{i}", "application/octet-stream", b"x" * i)
        writer.finish()
    return path


@pytest.mark.parametrize(
    ("top_level_every", "use_chunking", "index_types"),
    [
        (0, True, IndexType.ALL),
        (7, True, IndexType.ALL),
        (0, False, IndexType.ALL),
        (0, True, IndexType.NONE),
    ],
    ids=["chunked", "top-level messages between chunks", "no chunks", "no indexes"],
)
def test_the_fast_reader_gives_what_the_sequential_reader_gives(
    tmp_path: Path, top_level_every: int, use_chunking: bool, index_types: IndexType
) -> None:
    log = McapLog(_write(tmp_path / "run.mcap", top_level_every, use_chunking, index_types))
    assert log.state.complete
    everything = list(log.iter_messages())
    assert len(everything) == 90
    for topics in (["a"], ["b", "c"], list(TOPICS), ["absent"]):
        expected = list(log.iter_messages(topics))
        assert list(replay_read.iter_wanted(log, topics)) == expected
        runs = list(replay_read.wanted_runs(log, topics))
        assert all(runs) and [replay_read.as_record(m) for m in expected] == [
            record for run in runs for record in run
        ]
