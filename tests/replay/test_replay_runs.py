"""Replay of a fresh recording of the real demo system (real processes on Zenoh): both
components replay identically in-process and live, and a changed gain diverges where it
should. The live replays run the swapped component as a real process fed in lockstep."""

from __future__ import annotations

from pathlib import Path

import pytest

from components.runtime.replay import ReplayOptions, replay_recording
from components.runtime.replay_report import format_report
from tests.integration.conftest import demo_launch
from tests.replay.recordings import first_gain_divergence

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("replay-run")
    with demo_launch(out, seed=3, seconds=1.0) as launcher:
        codes = launcher.wait_exit(["sim", "controller"], timeout_s=60)
    assert codes == {"sim": 0, "controller": 0}
    return launcher.recording


@pytest.mark.parametrize("live", [False, True], ids=["in-process", "live"])
@pytest.mark.parametrize("name", ["controller", "sim"])
def test_replay_is_identical(recording: Path, name: str, live: bool, tmp_path: Path) -> None:
    out = tmp_path / "new.mcap"
    report = replay_recording(recording, name, ReplayOptions(live=live, out=out))
    assert report.exit_code == 0, format_report(report)
    assert report.steps == report.traces == 201
    output = "controller/command" if name == "controller" else "sim/joint_state"
    assert report.comparison.identical[output] == 201
    assert out.read_bytes()  # written; its content is checked on the golden recording


@pytest.mark.parametrize("live", [False, True], ids=["in-process", "live"])
def test_a_changed_gain_diverges_at_the_right_command(recording: Path, live: bool) -> None:
    options = ReplayOptions(sets=("gain_per_s=3.0",), live=live)
    report = replay_recording(recording, "controller", options)
    first = report.comparison.first
    assert report.exit_code == 1 and first is not None, format_report(report)
    expected_seq = first_gain_divergence(recording, 2.0, 3.0)
    assert (first.key, first.seq, first.path) == (
        "controller/command", expected_seq, "velocities_rad_s[0]")  # fmt: skip
    assert report.comparison.differing["controller/command"] == 201 - expected_seq
