"""Helpers of the replay tests: derive bad recordings from good ones, find expected answers."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import msgpack

from bus_schemas import JointState, StepTrace, decode
from components.recorder.reader import McapLog, RecordedMessage
from components.runtime.replay_writer import ReplayWriter

GOLDEN = Path(__file__).resolve().parents[1] / "golden"
DEMO = GOLDEN / "demo.mcap"

Edit = Callable[[RecordedMessage], RecordedMessage | None]


def rewrite(src: Path, dst: Path, edit: Edit | None = None, *, chunk_size: int = 1 << 20,
            metadata: dict[str, dict[str, str]] | None = None) -> Path:  # fmt: skip
    """Copy a recording message by message, through `edit` (None drops a message)."""
    log = McapLog(src)
    writer = ReplayWriter(dst, log.metadata if metadata is None else metadata,
                          chunk_size=chunk_size, compression="none")  # fmt: skip
    for m in log.iter_messages():
        out = edit(m) if edit is not None else m
        if out is not None:
            writer.write(out.topic, out.schema, out.payload, log_time_ns=out.log_time_ns,
                         publish_time_ns=out.publish_time_ns, sequence=out.sequence)  # fmt: skip
    writer.close()
    return dst


def retag(m: RecordedMessage, tag: str) -> RecordedMessage:
    """The same message claiming another schema (version), on a channel of that schema."""
    raw = msgpack.unpackb(m.payload)
    raw["type"] = tag
    payload = msgpack.packb(raw)
    assert isinstance(payload, bytes)
    return RecordedMessage(m.topic, tag, m.log_time_ns, m.publish_time_ns, m.sequence, payload)


def first_gain_divergence(path: Path, gain_a: float, gain_b: float) -> int:
    """The seq of the first controller command that gains a and b make different (the
    demo P controller: v = clip(gain * (target - q), ±max)), computed from the recording."""
    log = McapLog(path)

    config = json.loads(log.run_metadata()["processes"])["controller"]["config"]
    target, vmax = config.get("target_rad", 1.0), config.get("max_rad_s", 1.0)
    states = {
        m.sequence: decode(m.payload, expected=JointState)
        for m in log.iter_messages(["sim/joint_state"])
    }
    for m in log.iter_messages(["controller/step_trace"]):
        trace = decode(m.payload, expected=StepTrace)
        assert isinstance(trace, StepTrace)
        state = states[trace.consumed[-1].seq]
        assert isinstance(state, JointState)
        q = state.positions_rad[0]
        va, vb = (min(vmax, max(-vmax, g * (target - q))) for g in (gain_a, gain_b))
        if va != vb:
            (command,) = [r for r in trace.produced if r.key == "controller/command"]
            return command.seq
    raise AssertionError("the two gains never give different commands on this recording")
