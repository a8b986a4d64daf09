"""Replay of the golden demo recording and of recordings derived from it: divergences are
found where they are, bad recordings give one clear message and a non-zero exit."""

from __future__ import annotations

from pathlib import Path

import pytest

from components.recorder.reader import McapLog, RecordedMessage
from components.runtime.replay import ReplayOptions, replay_recording
from components.runtime.replay_config import ReplayError
from orchestrator.__main__ import main
from tests.replay.recordings import DEMO, first_gain_divergence, retag, rewrite


def test_a_changed_gain_diverges_at_the_first_command_it_changes() -> None:
    report = replay_recording(DEMO, "controller", ReplayOptions(sets=("gain_per_s=3.0",)))
    first = report.comparison.first
    assert first is not None and report.exit_code == 1
    assert (first.key, first.seq) == ("controller/command", first_gain_divergence(DEMO, 2.0, 3.0))
    assert first.path == "velocities_rad_s[0]"
    assert first.stamp_ns == first.seq * 5_000_000 and first.new != first.recorded
    # the replay is fed the recorded states, so every later command differs too
    assert report.comparison.differing["controller/command"] == 201 - first.seq
    assert report.comparison.identical["controller/step_trace"] == 201


def test_atol_absorbs_float_noise_only() -> None:
    tiny = ReplayOptions(sets=("gain_per_s=2.000000001",))
    assert replay_recording(DEMO, "controller", tiny).exit_code == 1
    loose = ReplayOptions(sets=tiny.sets, atol=1e-6)
    assert replay_recording(DEMO, "controller", loose).exit_code == 0


def test_the_new_recording_holds_the_replayed_outputs(tmp_path: Path) -> None:
    out = tmp_path / "new.mcap"
    sets = ("gain_per_s=3.0",)
    diverged = replay_recording(DEMO, "controller", ReplayOptions(sets=sets, out=out))
    new = McapLog(out)
    assert not new.truncated and new.metadata["replay"]["swapped"] == "controller"
    assert new.metadata["run"] == McapLog(DEMO).metadata["run"]
    assert new.topics() == McapLog(DEMO).topics()
    # the new file is what the changed controller does: replaying it with the change agrees
    assert replay_recording(out, "controller", ReplayOptions(sets=sets)).exit_code == 0
    # and the recorded sim, fed the new commands, departs one tick after the first new one
    sim = replay_recording(out, "sim").comparison.first
    assert diverged.comparison.first is not None and sim is not None
    assert (sim.key, sim.seq, sim.path) == (
        "sim/joint_state", diverged.comparison.first.seq + 1, "positions_rad[0]")  # fmt: skip


def test_a_truncated_recording_replays_what_it_holds(tmp_path: Path, capsys) -> None:
    chunked = rewrite(DEMO, tmp_path / "chunked.mcap", chunk_size=2048)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(chunked.read_bytes()[: chunked.stat().st_size // 2])
    report = replay_recording(cut, "controller")
    assert report.truncation and report.identical and report.exit_code == 3
    assert 20 < report.steps < 201
    assert main(["replay", str(cut), "--swap", "controller"]) == 3
    assert "TRUNCATED" in capsys.readouterr().out


def test_an_unknown_schema_version_names_the_key_and_schema(tmp_path: Path, capsys) -> None:
    def bump(m):
        if m.topic == "sim/joint_state" and m.sequence == 10:
            return retag(m, "control.JointState/2")
        return m

    path = rewrite(DEMO, tmp_path / "v2.mcap", bump)
    with pytest.raises(ReplayError, match=r"'sim/joint_state'.*'control\.JointState/2'"):
        replay_recording(path, "controller")
    assert main(["replay", str(path), "--swap", "controller"]) == 2
    err = capsys.readouterr().err
    assert "control.JointState/2" in err and "Traceback" not in err
    # the sim's own output topic matters too (its outputs are compared)
    with pytest.raises(ReplayError, match="'sim/joint_state'"):
        replay_recording(path, "sim")


def test_an_unknown_schema_on_a_topic_replay_ignores_does_not_matter(tmp_path: Path) -> None:
    def bump(m):
        return retag(m, "runtime.ComponentStats/2") if m.topic == "controller/stats" else m

    assert replay_recording(rewrite(DEMO, tmp_path / "s2.mcap", bump), "controller").exit_code == 0


def test_a_component_not_in_the_recording_names_those_that_are(capsys) -> None:
    assert main(["replay", str(DEMO), "--swap", "planner"]) == 2
    assert "'planner' is not in the recording; it has: controller, sim" in capsys.readouterr().err


def test_a_recording_without_the_component_step_traces(tmp_path: Path) -> None:
    path = rewrite(
        DEMO, tmp_path / "nt.mcap", lambda m: None if m.topic == "controller/step_trace" else m
    )
    with pytest.raises(ReplayError, match=r"no step traces of 'controller'.*step traces: sim"):
        replay_recording(path, "controller")


def test_a_lost_step_trace_is_named(tmp_path: Path) -> None:
    def drop(m):
        return None if (m.topic, m.sequence) == ("controller/step_trace", 50) else m

    path = rewrite(DEMO, tmp_path / "gap.mcap", drop)
    with pytest.raises(ReplayError, match="seq 51 where 50 was due"):
        replay_recording(path, "controller")


def test_errors_come_in_recording_order(tmp_path: Path) -> None:
    """Steps run once their chunk is taken in; a step's bad input still fails the replay
    before a later message of the same chunk (here a lost step trace) does."""

    def garble(m: RecordedMessage) -> RecordedMessage | None:
        if (m.topic, m.sequence) == ("controller/step_trace", 41):
            return None
        if (m.topic, m.sequence) == ("sim/joint_state", 40):
            return RecordedMessage(m.topic, m.schema, m.log_time_ns, m.publish_time_ns,
                                   m.sequence, b"\xc1")  # fmt: skip
        return m

    path = rewrite(DEMO, tmp_path / "both.mcap", garble)
    with pytest.raises(ReplayError, match="cannot decode an input of the recording"):
        replay_recording(path, "controller")
    later = rewrite(DEMO, tmp_path / "later.mcap", lambda m: garble(m) if m.sequence > 40 else m)
    with pytest.raises(ReplayError, match="seq 42 where 41 was due"):
        replay_recording(later, "controller")


def test_a_lost_input_stops_the_replay_there(tmp_path: Path) -> None:
    def drop(m):
        return None if (m.topic, m.sequence) == ("sim/joint_state", 70) else m

    report = replay_recording(rewrite(DEMO, tmp_path / "lost.mcap", drop), "controller")
    assert report.steps == 70 and report.exit_code == 3
    assert "sim/joint_state seq 70" in report.stalled


def test_recordings_replay_cannot_use(tmp_path: Path) -> None:
    bare = rewrite(DEMO, tmp_path / "bare.mcap", metadata={"run": {"seed": "0"}})
    with pytest.raises(ReplayError, match="no 'processes'"):
        replay_recording(bare, "controller")
    text = tmp_path / "notes.mcap"
    text.write_text("not a recording")
    with pytest.raises(ReplayError, match="not an MCAP"):
        replay_recording(text, "controller")
    with pytest.raises(ReplayError, match="no such recording"):
        replay_recording(tmp_path / "absent.mcap", "controller")
    with pytest.raises(ReplayError, match="cannot build 'controller'"):
        replay_recording(DEMO, "controller", ReplayOptions(sets=('gain_per_s="fast"',)))
    with pytest.raises(ReplayError, match="would overwrite"):
        replay_recording(DEMO, "controller", ReplayOptions(out=DEMO))
