"""Replay contract (STYLE §5.15): every re-runnable component of every golden recording
replays identically, in-process, from the current code."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from components.recorder.reader import McapLog
from components.runtime.replay import replay_recording
from components.runtime.replay_report import format_report
from tests.replay.recordings import GOLDEN


def _cases() -> list[tuple[Path, str]]:
    cases = []
    for path in sorted(GOLDEN.glob("*.mcap")):
        processes = json.loads(McapLog(path).run_metadata()["processes"])
        cases += [(path, n) for n, e in sorted(processes.items()) if e["replay"] == "rerun"]
    return cases


def test_there_are_golden_recordings() -> None:
    assert _cases(), f"no golden recordings in {GOLDEN} (scripts/make_golden_recordings.py)"


@pytest.mark.parametrize("recording,name", _cases(), ids=lambda c: getattr(c, "stem", c))
def test_replay_reproduces_the_golden_recording(recording: Path, name: str) -> None:
    report = replay_recording(recording, name)
    assert report.identical and report.exit_code == 0, format_report(report)
    assert report.steps == report.traces > 0
    assert sum(report.comparison.identical.values()) >= 2 * report.steps
