"""The recorder: exactly the bytes that were sent; a SIGKILL loses at most ~100 ms."""

from __future__ import annotations

import os
import signal
import threading
import time
from collections import defaultdict
from pathlib import Path

from components.recorder.reader import McapLog
from components.runtime.bus import Bus, BusConfig
from orchestrator.recording_info import describe, format_info
from tests.integration.conftest import demo_launch


class Tap:
    """A subscriber of our own on every key of the run: what was really sent, and when."""

    def __init__(self, run_id: str, endpoint: str) -> None:
        self.received: dict[str, list[bytes]] = defaultdict(list)
        self.times: list[tuple[float, str, int]] = []
        self.lock = threading.Lock()
        self.count = 0
        self.enough = threading.Event()
        self.bus = Bus(BusConfig(run_id=run_id, connect=(endpoint,)))
        self.bus.subscribe("**", self._on)

    def _on(self, topic: str, payload: bytes) -> None:
        with self.lock:
            self.received[topic].append(payload)
            self.times.append((time.monotonic(), topic, len(self.received[topic]) - 1))
            self.count += 1
            if self.count >= 3000:
                self.enough.set()


def test_recording_holds_exactly_the_bytes_sent(tmp_path: Path) -> None:
    with demo_launch(tmp_path, seconds=1.0, start=False) as launcher:
        launcher.start_infrastructure()
        tap = Tap(launcher.plan.run_id, launcher.endpoint)
        launcher.start_components()
        launcher.wait_exit(["sim", "controller"], timeout_s=60)
        launcher.stop()
        tap.bus.close()
    recorded: dict[str, list[bytes]] = defaultdict(list)
    log = McapLog(launcher.recording)
    for m in log.iter_messages():
        recorded[m.topic].append(m.payload)
    assert not log.truncated
    assert dict(recorded) == dict(tap.received)
    assert log.audit()["missing"] == 0
    assert log.run_metadata()["test"] == "integration"
    info = describe(launcher.recording)
    assert info.total_missing == 0
    assert info.topics["sim/joint_state"].schema == "control.JointState/1"
    assert "sim/joint_state" in format_info(info)


def test_sigkilled_recorder_leaves_a_readable_file_missing_at_most_the_last_100ms(
    tmp_path: Path,
) -> None:
    with demo_launch(tmp_path, seconds=None, start=False) as launcher:
        launcher.start_infrastructure()
        tap = Tap(launcher.plan.run_id, launcher.endpoint)
        launcher.start_components()
        assert tap.enough.wait(timeout=60)
        killed_at = time.monotonic()
        os.kill(launcher.processes.procs["recorder"].pid, signal.SIGKILL)
        launcher.processes.procs["recorder"].wait()
        tap.bus.close()
    log = McapLog(launcher.recording)
    assert log.truncated
    got: set[tuple[str, int]] = set()
    index: dict[str, int] = defaultdict(int)
    for m in log.iter_messages():
        got.add((m.topic, index[m.topic]))
        index[m.topic] += 1
    assert got, "nothing recovered from the killed recorder's file"
    # Everything received by our tap more than 150 ms before the kill (100 ms chunk bound plus
    # the recorder's own queue) must be in the file.
    old = [(topic, i) for t, topic, i in tap.times if t < killed_at - 0.15]
    lost = [x for x in old if x not in got]
    assert not lost, f"{len(lost)} messages older than 150 ms lost, e.g. {lost[:3]}"
    info = describe(launcher.recording)
    assert not info.complete and "TRUNCATED" in format_info(info)
