"""Replay up to a simulation time (``--until``), and the comparison of two whole recordings
(the whole-system determinism check), on the golden demo recording and edited copies."""

from __future__ import annotations

from pathlib import Path

import msgspec

from bus_schemas import JointCommand, decode, encode
from components.recorder.reader import McapLog, RecordedMessage
from components.runtime import replay_read
from components.runtime.replay import ReplayOptions, replay_recording
from components.runtime.replay_determinism import compare_recordings
from components.runtime.replay_report import format_report
from orchestrator.replay_cli import replay_command
from tests.replay.recordings import DEMO, first_gain_divergence, rewrite

PERIOD_NS = 5_000_000  # the demo's tick


def test_until_replays_only_the_ticks_up_to_it_and_says_so() -> None:
    report = replay_recording(DEMO, "controller", ReplayOptions(until_ns=50 * PERIOD_NS))
    assert report.exit_code == 0, format_report(report)
    assert report.steps == 51
    assert report.comparison.identical["controller/command"] == 51
    assert not report.comparison.unverified and not report.comparison.differing
    text = format_report(report)
    assert "up to 0.250 s" in text and "later ones not replayed" in text


def test_a_divergence_after_until_is_not_reported_and_one_before_is() -> None:
    seq = first_gain_divergence(DEMO, 2.0, 3.0)
    sets = ("gain_per_s=3.0",)
    before = replay_recording(
        DEMO, "controller", ReplayOptions(sets=sets, until_ns=seq * PERIOD_NS)
    )
    first = before.comparison.first
    assert before.exit_code == 1 and first is not None and first.seq == seq
    cut = (seq - 1) * PERIOD_NS
    after = replay_recording(DEMO, "controller", ReplayOptions(sets=sets, until_ns=cut))
    assert after.exit_code == 0 and after.steps == seq, format_report(after)


def test_until_on_the_command_line(capsys: object) -> None:
    assert replay_command(DEMO, "sim", until_s=0.1) == 0
    out = capsys.readouterr().out  # type: ignore[attr-defined]
    assert "21 recorded steps up to 0.100 s" in out


def test_a_recording_is_identical_to_itself_on_every_key_but_stats() -> None:
    result = compare_recordings(DEMO, DEMO)
    assert result.identical, result.describe()
    assert set(result.compared) == {"controller/command", "controller/step_trace",
                                    "sim/joint_state", "sim/step_trace"}  # fmt: skip
    assert result.compared["sim/joint_state"] == 201


def _change_command(seq: int, dv: float):  # type: ignore[no-untyped-def]
    def edit(m: RecordedMessage) -> RecordedMessage:
        if m.topic != "controller/command" or m.sequence != seq:
            return m
        cmd = decode(m.payload, expected=JointCommand)
        assert isinstance(cmd, JointCommand)
        v = (cmd.velocities_rad_s[0] + dv, *cmd.velocities_rad_s[1:])
        payload = encode(msgspec.structs.replace(cmd, velocities_rad_s=v))
        return RecordedMessage(m.topic, m.schema, m.log_time_ns, m.publish_time_ns,
                               m.sequence, payload)  # fmt: skip

    return edit


def test_one_changed_payload_is_named_by_key_index_and_field(tmp_path: Path) -> None:
    changed = rewrite(DEMO, tmp_path / "changed.mcap", _change_command(120, 1e-12))
    result = compare_recordings(DEMO, changed)
    assert not result.identical
    (diff,) = result.differences
    assert (diff.key, diff.index, diff.stamp_ns) == ("controller/command", 120, 120 * PERIOD_NS)
    assert diff.detail.startswith("field velocities_rad_s[0]: ")


def test_a_shorter_tail_is_accepted_but_missing_messages_before_the_horizon_are_not(
    tmp_path: Path,
) -> None:
    def cut_at(stamp_ns: int):  # type: ignore[no-untyped-def]
        return lambda m: m if m.publish_time_ns <= stamp_ns else None

    shorter = rewrite(DEMO, tmp_path / "short.mcap", cut_at(190 * PERIOD_NS))
    assert compare_recordings(DEMO, shorter).identical  # the tail after the horizon
    early = compare_recordings(DEMO, shorter, horizon_ns=195 * PERIOD_NS)
    assert not early.identical
    assert {d.key for d in early.differences} >= {"sim/joint_state", "controller/command"}
    assert "196 vs 191 messages stamped <= the horizon" in early.describe()


def test_the_fast_reader_gives_what_the_recording_reader_gives() -> None:
    log = McapLog(DEMO)
    topics = ["sim/joint_state", "controller/step_trace"]
    expected = list(log.iter_messages(topics))
    assert len(expected) == 402
    assert list(replay_read.iter_wanted(log, topics)) == expected
    assert list(replay_read.iter_wanted(log, None)) == list(log.iter_messages())
