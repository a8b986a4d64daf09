"""The sim as a real process (``python -m components.runtime``) in lockstep with a scripted
command publisher in the test, over Zenoh on loopback."""

from __future__ import annotations

import json
import queue
import secrets
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import SCENARIO

from bus_schemas import CameraImage, Header, JointCommand, JointState, StepTrace, decode, encode
from components.runtime.bus import Bus, BusConfig
from orchestrator.launcher import free_port

pytestmark = [pytest.mark.integration, pytest.mark.sim]
P = 5_000_000
LAST_TICK = 24  # frames taken at ticks 0 and 20 are published 4 ticks later
ROOT = Path(__file__).resolve().parents[2]


def _start_sim(run_id: str, endpoint: str, log: Path) -> subprocess.Popen[bytes]:
    config = {"scenario": str(SCENARIO), "image_width_px": 160, "image_height_px": 120}
    argv = [
        sys.executable,
        "-m",
        "components.runtime",
        "--component",
        "sim.component:SimComponent",
        "--config",
        json.dumps(config),
        "--run-id",
        run_id,
        "--connect",
        endpoint,
        "--wait-for",
        "controller",
        "--until-ns",
        str(LAST_TICK * P),
        "--seed",
        "4",
    ]
    with log.open("wb") as err:
        return subprocess.Popen(argv, cwd=ROOT, stdout=err, stderr=subprocess.STDOUT)


def test_sim_process_runs_in_lockstep_with_commands(tmp_path: Path) -> None:
    run_id, endpoint = f"t{secrets.token_hex(4)}", f"tcp/127.0.0.1:{free_port()}"
    bus = Bus(BusConfig(run_id=run_id, listen=(endpoint,)))
    received: queue.SimpleQueue[tuple[str, bytes]] = queue.SimpleQueue()
    for topic in ("sim/joint_state", "sim/image", "sim/step_trace"):
        bus.subscribe(topic, lambda t, p: received.put((t, p)))
    command = bus.publisher("controller/command")
    bus.declare_alive("controller")
    log = tmp_path / "sim.log"
    proc = _start_sim(run_id, endpoint, log)
    states: list[JointState] = []
    others: list[object] = []
    try:
        names: tuple[str, ...] = ()
        while len(states) <= LAST_TICK:
            timeout = 120.0 if not states else 20.0  # the first tick builds the world
            topic, payload = received.get(timeout=timeout)
            message = decode(payload)
            if topic != "sim/joint_state":
                others.append(message)
                continue
            assert isinstance(message, JointState)
            k = len(states)
            assert message.header.stamp_ns == k * P, "states out of lockstep"
            states.append(message)
            names = message.names
            velocity = [0.0] * len(names)
            velocity[1] = 0.5
            command(
                encode(
                    JointCommand(
                        header=Header(stamp_ns=k * P, seq=k, source="controller"),
                        names=names,
                        velocities_rad_s=tuple(velocity),
                    )
                )
            )
        assert proc.wait(timeout=60) == 0, log.read_text()
        while not received.empty():
            others.append(decode(received.get_nowait()[1]))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        bus.close()
    traces = {t.now_ns: t for t in others if isinstance(t, StepTrace)}
    for k in range(1, LAST_TICK + 1):
        consumed = [(r.key, r.seq) for r in traces[k * P].consumed]
        assert consumed == [("controller/command", k - 1)], f"tick {k} consumed {consumed}"
    assert traces[0].consumed == ()
    images = [m for m in others if isinstance(m, CameraImage)]
    assert [m.header.stamp_ns for m in images] == [0, 20 * P]
    moved = states[LAST_TICK].positions_rad[1] - states[0].positions_rad[1]
    assert moved == pytest.approx(0.5 * LAST_TICK * P * 1e-9, abs=2e-3)
