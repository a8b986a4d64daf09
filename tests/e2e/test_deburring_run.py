"""End to end: the whole system as real processes on a reduced deburring run (one hole)."""

from __future__ import annotations

import json
import os
import signal
import threading
from pathlib import Path

import msgpack
import numpy as np
import pytest

from components.recorder.reader import McapLog
from components.runtime.bus import Bus, BusConfig
from orchestrator.launch import LaunchOptions, launch
from orchestrator.launcher import Launcher
from orchestrator.recording_info import describe

pytestmark = [pytest.mark.e2e, pytest.mark.sim]

SCENARIO = Path("scenarios/deburring.toml")
# One hole; the head camera keeps its 640x480: at 320x240 the drill's 4 cm tags are too few
# pixels for the millimetre the hole needs (measured: 4.6 mm lateral error, no convergence).
REDUCED = ('fsm.goal=["h1"]',)
TOPICS = ("sim/joint_state", "controller/command", "vision/object_poses", "fsm/state")


def reduced(out: Path, seed: int = 1) -> LaunchOptions:
    return LaunchOptions(scenario=SCENARIO, seed=seed, out=out, sets=REDUCED, wall_timeout_s=400)


def test_reduced_run_succeeds_and_its_summary_holds_the_figures(tmp_path: Path) -> None:
    code = launch(reduced(tmp_path))
    summary = json.loads((tmp_path / "summary.json").read_text())
    holes = {h["name"]: h for h in summary["holes"]}
    assert holes["h1"]["success"], summary
    assert holes["h1"]["depth_m"] >= 0.015
    assert holes["h1"]["lateral_error_m"] < 0.002  # inside the 2 mm radial clearance
    assert holes["h1"]["max_contact_force_n"] <= 5.0
    assert summary["final_state"] == "done" and summary["returned_home"]
    assert summary["faults"]["localisation_error"]["distance_m"] > 0.0  # the faults were on
    assert summary["real_time_factor"] > 0 and summary["sim_time_s"] > 0
    assert code == 0 and summary["success"]
    info = describe(tmp_path / "run.mcap")
    assert info.complete and info.total_missing == 0
    for topic in TOPICS:
        assert info.topics[topic].count > 0, topic


def test_killing_a_component_fails_the_run_naming_it_and_leaves_no_process(
    tmp_path: Path,
) -> None:
    pids: dict[str, int] = {}

    def kill_vision(launcher: Launcher) -> None:
        pids.update({n: p.pid for n, p in launcher.processes.procs.items()})
        os.kill(pids["vision"], signal.SIGKILL)

    code = launch(reduced(tmp_path, seed=2), on_started=kill_vision)
    assert code == 1
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert "vision" in summary["failure"]
    assert set(pids) >= {"sim", "vision", "planner", "controller", "fsm", "recorder"}
    for name, pid in pids.items():
        assert not Path(f"/proc/{pid}").exists(), f"{name} (pid {pid}) survived the run"
    assert McapLog(tmp_path / "run.mcap").state.complete


def test_malformed_messages_on_every_key_do_not_change_the_outcome(tmp_path: Path) -> None:
    stop = threading.Event()
    topics = [
        *TOPICS, "sim/image", "fsm/activation", "fsm/plan_request", "planner/plan",
        "controller/task_errors",
    ]  # fmt: skip

    def inject(launcher: Launcher) -> None:
        rng = np.random.default_rng(0)
        bus = Bus(BusConfig(run_id=launcher.plan.run_id, connect=(launcher.endpoint,)))
        pubs = [bus.publisher(t) for t in topics]
        wrong_version = msgpack.packb({"type": "control.JointState/7", "header": {}})
        assert isinstance(wrong_version, bytes)
        while not stop.wait(0.05):
            for pub in pubs:
                pub(rng.integers(0, 256, 40, dtype=np.uint8).tobytes())
                pub(wrong_version)
        bus.close()

    try:
        code = launch(reduced(tmp_path), on_started=inject)
    finally:
        stop.set()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert code == 0 and summary["success"], summary
    info = describe(tmp_path / "run.mcap")
    faults = sum(t.count for name, t in info.topics.items() if name.endswith("/fault"))
    assert faults > 0
