"""The recorder's MCAP file: standard MCAP for the official readers, images in chunks of their
own that the replay's fast reader skips, file order = receive order."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
import zstandard
from mcap.reader import make_reader
from mcap.records import Chunk, MessageIndex
from mcap.stream_reader import StreamReader

import bus_schemas as bs
from components.recorder.mcap_writer import RecordingWriter
from components.recorder.reader import McapLog
from components.runtime import replay_read

Sent = list[tuple[str, bytes, int]]
_MESSAGE = struct.Struct("<BQHIQQ")  # opcode, length, channel id, sequence, log time, publish time


def _joint_state(seq: int) -> bytes:
    return bs.encode(bs.JointState(
        header=bs.Header(stamp_ns=seq * 1_000_000, seq=seq, source="sim"),
        names=("a", "b"), positions_rad=(0.1 * seq, 0.2), velocities_rad_s=(0.0, 0.0),
        base_odometry=bs.Pose2D(x_m=0.0, y_m=0.0, yaw_rad=0.0),
    ))  # fmt: skip


def _image(seq: int) -> bytes:
    pixels = np.random.default_rng(seq).integers(0, 256, (240, 320, 3), dtype=np.uint8)
    return bs.encode(bs.CameraImage(
        header=bs.Header(stamp_ns=seq * 1_000_000, seq=seq // 10, source="sim"),
        camera="head", frame="cam", encoding="rgb8", width_px=320, height_px=240,
        intrinsics=bs.CameraIntrinsics(fx_px=100.0, fy_px=100.0, cx_px=159.5, cy_px=119.5),
        pixels=bs.from_numpy(pixels),
    ))  # fmt: skip


def _record(path: Path, compression: str = "zstd") -> Sent:
    """A run's worth of traffic: joint states, an image every 10 of them, one garbage payload,
    with a flush (the recorder's time bound) now and then."""
    writer = RecordingWriter(
        path, metadata={"test": "file"}, compression=compression, flush_interval_s=0.0
    )
    sent: Sent = []
    for seq in range(400):
        messages = [("sim/joint_state", _joint_state(seq))]
        if seq % 10 == 5:
            messages.append(("sim/image", _image(seq)))
        if seq == 123:
            messages.append(("x/garbage", b"not msgpack"))
        for topic, payload in messages:
            log_time = 1_000_000_000 + len(sent)
            writer.write(topic, payload, log_time)
            sent.append((topic, payload, log_time))
        if seq % 70 == 0:
            writer.maybe_flush()  # (the time bound, always reached here)
    writer.close({"audit": "{}"})
    return sent


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_the_official_reader_reads_every_message_in_order_with_valid_crcs(
    tmp_path: Path, compression: str
) -> None:
    path = tmp_path / "run.mcap"
    sent = _record(path, compression)
    with open(path, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        got = [(c.topic, m.data, m.log_time) for _, c, m in reader.iter_messages()]
        summary = reader.get_summary()
        names = [m.name for m in reader.iter_metadata()]
    assert got == sent
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == len(sent)
    by_topic = {c.topic: summary.statistics.channel_message_counts[i]
                for i, c in summary.channels.items()}  # fmt: skip
    assert by_topic == {"sim/joint_state": 400, "sim/image": 40, "x/garbage": 1}
    assert names == ["run", "recorder"]
    ours = McapLog(path)
    assert [(m.topic, m.payload, m.log_time_ns) for m in ours.iter_messages()] == sent
    assert not ours.truncated


def test_each_image_is_a_chunk_of_its_own_and_the_message_indexes_point_at_the_messages(
    tmp_path: Path,
) -> None:
    path = tmp_path / "run.mcap"
    sent = _record(path)
    with open(path, "rb") as stream:
        records = list(StreamReader(stream, emit_chunks=True, validate_crcs=True).records)
    in_file_order: Sent = []
    channels = McapLog(path).state.channels
    for i, record in enumerate(records):
        if not isinstance(record, Chunk):
            continue
        data = zstandard.ZstdDecompressor().decompress(
            record.data, max_output_size=record.uncompressed_size
        )
        entries = []  # (offset, channel, log time) of each message index entry after the chunk
        for index in records[i + 1 :]:
            if not isinstance(index, MessageIndex):
                break
            entries += [(offset, index.channel_id, t) for t, offset in index.records]
        for offset, channel, log_time in sorted(entries):
            opcode, length, cid, _, at, _ = _MESSAGE.unpack_from(data, offset)
            assert (opcode, cid, at) == (0x05, channel, log_time)
            payload = data[offset + _MESSAGE.size : offset + 9 + length]
            in_file_order.append((channels[cid][0], payload, log_time))
        if {channels[c][0] for _, c, _ in entries} == {"sim/image"}:
            assert len(entries) == 1
        else:
            assert "sim/image" not in {channels[c][0] for _, c, _ in entries}
    assert in_file_order == sent


def test_the_fast_reader_skips_image_chunks_without_reading_them(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    _record(path)
    log = McapLog(path)
    topics = ["sim/joint_state", "x/garbage"]
    expected = list(log.iter_messages(topics))
    assert len(expected) == 401
    assert list(replay_read.iter_wanted(log, topics)) == expected
    with_images = [*topics, "sim/image"]
    assert list(replay_read.iter_wanted(log, with_images)) == list(log.iter_messages(with_images))
    # Garble the compressed data of every image chunk (after the log has learned the channels):
    # a reader of the other keys never touches it.
    data = bytearray(path.read_bytes())
    with open(path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    image_channel = next(cid for cid, (t, _) in log.state.channels.items() if t == "sim/image")
    garbled = 0
    for index in summary.chunk_indexes:
        if set(index.message_index_offsets) == {image_channel}:
            end = index.chunk_start_offset + index.chunk_length
            data[end - index.compressed_size : end] = b"\0" * index.compressed_size
            garbled += 1
    assert garbled == 40
    path.write_bytes(bytes(data))
    assert list(replay_read.iter_wanted(log, topics)) == expected
    with pytest.raises(zstandard.ZstdError):
        list(replay_read.iter_wanted(log, ["sim/image"]))


def test_a_file_cut_inside_an_image_chunk_gives_every_message_before_it(tmp_path: Path) -> None:
    """What a SIGKILL leaves: complete chunks, then part of one (here an image's)."""
    path = tmp_path / "run.mcap"
    sent = _record(path)
    data = path.read_bytes()
    with open(path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    log = McapLog(path)
    image_channel = next(cid for cid, (t, _) in log.state.channels.items() if t == "sim/image")
    images = [i for i in summary.chunk_indexes if set(i.message_index_offsets) == {image_channel}]
    cut_in = images[len(images) // 2]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: cut_in.chunk_start_offset + cut_in.chunk_length // 2])
    before = sum(i.message_end_time < cut_in.message_start_time for i in summary.chunk_indexes)
    assert before > 0
    truncated = McapLog(cut)
    got = [(m.topic, m.payload, m.log_time_ns) for m in truncated.iter_messages()]
    assert truncated.truncated
    assert got == [m for m in sent if m[2] < cut_in.message_start_time]
    assert list(replay_read.iter_wanted(truncated, ["sim/joint_state"])) == list(
        truncated.iter_messages(["sim/joint_state"])
    )
