"""Two real component processes under the barrier, over Zenoh on loopback."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from bus_schemas import Fault, JointState, SchemaError, decode
from components.recorder.reader import McapLog
from components.runtime.bus import Bus, BusConfig
from tests.integration.conftest import demo_launch


def payloads_by_topic(
    path: Path, skip_nouns: tuple[str, ...] = ("stats",)
) -> dict[str, list[bytes]]:
    out: dict[str, list[bytes]] = defaultdict(list)
    for m in McapLog(path).iter_messages():
        if m.topic.rsplit("/", 1)[-1] not in skip_nouns:
            out[m.topic].append(m.payload)
    return dict(out)


def test_two_components_exchange_under_the_barrier(tmp_path: Path) -> None:
    with demo_launch(tmp_path, seconds=1.0) as launcher:
        codes = launcher.wait_exit(["sim", "controller"], timeout_s=60)
    assert codes == {"sim": 0, "controller": 0}
    topics = payloads_by_topic(launcher.recording)
    states = [decode(p) for p in topics["sim/joint_state"]]
    assert len(states) == 201  # ticks 0..200 at 5 ms
    assert [s.header.stamp_ns for s in states] == [k * 5_000_000 for k in range(201)]
    assert len(topics["controller/command"]) >= 200
    q = [s.positions_rad[0] for s in states if isinstance(s, JointState)]
    # 1 s of P control (gain 2/s, saturated at 1 rad/s) from 0 towards 1 rad
    assert 0.8 < q[-1] < 0.9 and np.all(np.diff(q[::20]) > 0)


def test_a_run_without_recorder_steps_the_two_components_alone(tmp_path: Path) -> None:
    # what `bench/bus.py` times as the tick between two processes: nothing else subscribed.
    # Both exit 0 only after their last tick (1 s), which the barrier lets run only once the
    # other's messages of every tick before it have arrived.
    with demo_launch(tmp_path, seconds=1.0, record=False) as launcher:
        codes = launcher.wait_exit(["sim", "controller"], timeout_s=60)
    assert codes == {"sim": 0, "controller": 0}
    assert "recorder" not in launcher.processes.procs
    assert not launcher.recording.exists()


def _hog() -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-c", "while True: pass"])


def test_same_seed_gives_identical_payloads_whatever_the_scheduling(tmp_path: Path) -> None:
    with demo_launch(tmp_path / "a", seed=5) as a:
        a.wait_exit(["sim", "controller"], timeout_s=60)
    hogs = [_hog() for _ in range(2)]  # both cores busy: a very different interleaving
    try:
        with demo_launch(tmp_path / "b", seed=5) as b:
            b.wait_exit(["sim", "controller"], timeout_s=120)
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    with demo_launch(tmp_path / "c", seed=6) as c:
        c.wait_exit(["sim", "controller"], timeout_s=60)
    run_a, run_b = payloads_by_topic(a.recording), payloads_by_topic(b.recording)
    assert run_a.keys() == run_b.keys()
    for topic in run_a:
        assert run_a[topic] == run_b[topic], f"{topic} differs between two runs with one seed"
    run_c = payloads_by_topic(c.recording)
    assert run_c["sim/joint_state"] != run_a["sim/joint_state"]  # the encoder noise is seeded


def test_garbage_on_inputs_is_counted_and_does_not_change_the_run(tmp_path: Path) -> None:
    with demo_launch(tmp_path / "clean", seed=1, seconds=1.0) as clean:
        clean.wait_exit(["sim", "controller"], timeout_s=60)
    expected = payloads_by_topic(clean.recording)["controller/command"]
    seen = {"faults": 0, "commands": 0}
    enough = threading.Event()

    def count(kind: str, payload: bytes) -> None:
        try:
            decode(payload)
        except SchemaError:
            return  # our own junk, delivered back to our session's subscribers
        seen[kind] += 1
        if seen["faults"] >= 40 and seen["commands"] >= len(expected):
            enough.set()

    # The dirty run keeps going until every junk message was handled and it has produced at
    # least the clean run's commands (a run that ended first would leave junk unread).
    with demo_launch(tmp_path / "dirty", seed=1, seconds=None, start=False) as dirty:
        dirty.start_infrastructure()
        bus = Bus(BusConfig(run_id=dirty.plan.run_id, connect=(dirty.endpoint,)))
        try:
            bus.subscribe("*/fault", lambda t, p: count("faults", p))
            bus.subscribe("controller/command", lambda t, p: count("commands", p))
            junk = {t: bus.publisher(t) for t in ("sim/joint_state", "controller/command")}
            peers_seen = threading.Condition()
            alive: set[str] = set()

            def on_alive(name: str, up: bool) -> None:
                with peers_seen:
                    if up:
                        alive.add(name)
                    peers_seen.notify_all()

            bus.watch_alive(on_alive)
            dirty.start_components()
            # Junk sent before this session knows the components' subscriptions would be lost
            # in transport, not rejected: wait until this session sees their tokens (declared
            # after their subscribers).
            with peers_seen:
                assert peers_seen.wait_for(lambda: {"sim", "controller"} <= alive, 30), alive
            rng = np.random.default_rng(0)
            for k in range(40):
                junk["sim/joint_state" if k % 2 else "controller/command"](
                    rng.integers(0, 256, 30, dtype=np.uint8).tobytes()
                )
            assert enough.wait(timeout=60), seen
        finally:
            bus.close()
    assert {n: dirty.processes.exit_code(n) for n in ("sim", "controller")} == {
        "sim": 0,
        "controller": 0,
    }
    dirty_topics = payloads_by_topic(dirty.recording)
    assert dirty_topics["controller/command"][: len(expected)] == expected
    decoded = [
        decode(p) for t in ("sim/fault", "controller/fault") for p in dirty_topics.get(t, [])
    ]
    faults = [f for f in decoded if isinstance(f, Fault)]
    assert faults and len(faults) == len(decoded)
    assert all(f.kind == "rejected_message" for f in faults)
    assert len(faults) == 40
    assert "not a msgpack message" in faults[0].message or "not a message" in faults[0].message


def test_a_dead_process_is_seen_through_its_liveliness_token(tmp_path: Path) -> None:
    seen = threading.Event()
    died_at: list[float] = []

    def on_death(name: str) -> None:
        died_at.append(time.monotonic())
        seen.set()

    with demo_launch(tmp_path, seconds=None) as launcher:
        launcher._on_death = on_death
        killed_at = time.monotonic()
        os.kill(launcher.processes.procs["controller"].pid, signal.SIGKILL)
        assert seen.wait(timeout=5.0), "death of the controller was never noticed"
        latency = died_at[0] - killed_at
        assert [name for name, _ in launcher.deaths] == ["controller"]
    print(f"death noticed after {latency * 1e3:.1f} ms")
    assert latency < 1.0
