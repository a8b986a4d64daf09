"""Bus benchmarks (`make bench`): barrier tick round trip, codec time, recorder throughput.

Prints medians over several runs. Goals (issue 2): tick round trip between two processes
≤ 150 µs (printed too: the same tick in a recorded run, and a plain Zenoh round trip), joint-state
encode+decode ≤ 5 µs, recorder ≥ 100,000 small messages/s and ≥ 300 MB/s of images with zero
drops. `--only codec|tick|recorder` runs one part; `--split` adds the CPU time each process of
the tick bench spends per tick.
"""

from __future__ import annotations

import argparse
import os
import secrets
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import timeit
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import zenoh

import bus_schemas as bs
from components.recorder.reader import McapLog
from components.runtime.bus import Bus, BusConfig
from orchestrator.cpu_latency import CpuWakeLatency
from orchestrator.graph import DEMO_GRAPH, load_graph
from orchestrator.launcher import Launcher, RunPlan, free_port


def tiago_joint_state() -> bs.JointState:
    names = (
        "torso_lift_joint",
        *(f"arm_{i}_joint" for i in range(1, 8)),
        "head_1_joint",
        "head_2_joint",
    )
    return bs.JointState(
        header=bs.Header(stamp_ns=123_456_789, seq=42, source="sim"),
        names=names,
        positions_rad=tuple(np.linspace(-1, 1, 10).tolist()),
        velocities_rad_s=(0.0,) * 10,
        base_odometry=bs.Pose2D(x_m=1.0, y_m=2.0, yaw_rad=0.5),
    )


def bench_codec(runs: int) -> float:
    msg = tiago_joint_state()
    per_run = []
    for _ in range(runs):
        n = 50_000
        per_run.append(timeit.timeit(lambda: bs.decode(bs.encode(msg)), number=n) / n)
    return statistics.median(per_run)


def tick_plan(tmp: str, ticks: int, awake: bool, record: bool = True) -> RunPlan:
    """The demo graph (sim <-> controller, 10 joints) for `ticks` ticks."""
    return RunPlan(
        graph=load_graph(DEMO_GRAPH),
        run_id=f"b{secrets.token_hex(3)}",
        out_dir=Path(tmp),
        until_ns=ticks * 5_000_000,
        config_overrides={"sim": {"joints": 10}},
        hold_cpus_awake=awake,
        record=record,
    )


def bench_tick_round_trip(
    runs: int, ticks: int, cpu: list[dict[str, float]] | None = None, awake: bool = True
) -> float:
    """Median over runs of (wall time of the run) / ticks, sim <-> controller, 10 joints, in a
    recorded run (the recorder subscribes to every key; its log times give the ticks' times).

    Args:
        cpu: If given, gets one entry per run: CPU seconds per tick of each process.
        awake: Hold the CPUs out of deep idle states, as the launcher does by default.
    """
    per_tick = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as tmp:
            with Launcher(tick_plan(tmp, ticks, awake)) as launcher:
                sampler = CpuSampler(launcher) if cpu is not None else None
                launcher.wait_exit(["sim", "controller"], timeout_s=600)
            stamps = [
                m.log_time_ns
                for m in McapLog(launcher.recording).iter_messages(["sim/joint_state"])
            ]
        tick_s = (stamps[-1] - stamps[0]) / (len(stamps) - 1) * 1e-9
        per_tick.append(tick_s)
        if sampler is not None and cpu is not None:
            cpu.append({n: rate * tick_s for n, rate in sampler.rates().items()})
    return statistics.median(per_tick)


def bench_tick_two_processes(ticks: int, awake: bool = True) -> float:
    """Tick round trip of the sim and controller alone: no recorder, nothing else subscribed.
    With nobody to log the ticks' times, a run of `ticks` ticks and one of a fifth of them are
    timed from the moment both are alive to their exit; the difference cancels start and stop."""

    def wall_s(n: int) -> float:
        with tempfile.TemporaryDirectory() as tmp:
            with Launcher(tick_plan(tmp, n, awake, record=False)) as launcher:
                start = time.perf_counter()
                launcher.wait_exit(["sim", "controller"], timeout_s=600)
                return time.perf_counter() - start

    short = ticks // 5
    return (wall_s(ticks) - wall_s(short)) / (ticks - short)


def bench_plain_round_trip(n: int, awake: bool = True) -> float:
    """Median round trip of a bare payload between this process and a pong process: our
    session settings and publishers, no runtime, codec, barrier or recorder (the floor the
    tick round trip stands on, measured on the same machine at the same time)."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    run_id = f"p{secrets.token_hex(3)}"
    bus = Bus(BusConfig(run_id=run_id, listen=(endpoint,)))
    ping, pong = bus.publisher("bench/ping"), bus.topic_queue("bench/pong")
    cmd = [sys.executable, __file__, "--pong", endpoint, run_id]
    peer = subprocess.Popen(cmd)
    cpus = CpuWakeLatency(0)
    if awake:
        cpus.hold()
    try:
        padding = bytes(392)  # with the sequence number, about a joint state's size
        while pong.try_take() is None:  # until the pong process answers
            ping(bytes(8) + padding)
            time.sleep(0.01)
        times = []
        for i in range(1, n + 1):
            payload = i.to_bytes(8, "little") + padding
            start = time.perf_counter()
            ping(payload)
            while pong.take() != payload:  # skip the start-up's extra answers
                pass
            times.append(time.perf_counter() - start)
        ping(b"")  # stop
        peer.wait(timeout=30)
    finally:
        if peer.poll() is None:
            peer.kill()
        bus.close()
        cpus.release()
    return statistics.median(times)


def run_pong(endpoint: str, run_id: str) -> None:
    """The other side of `bench_plain_round_trip`: echo every payload until an empty one."""
    bus = Bus(BusConfig(run_id=run_id, connect=(endpoint,)))
    pong, ping = bus.publisher("bench/pong"), bus.topic_queue("bench/ping")
    while payload := ping.take():
        pong(payload)
    bus.close()


def cpu_seconds(pid: int) -> float | None:
    """User + system CPU time of a running process; None once it has exited."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class CpuSampler:
    """Samples the CPU time of a run's processes (and this one, the router) every 50 ms while
    the sim and controller run, from a thread of its own."""

    def __init__(self, launcher: Launcher) -> None:
        self._pids = {n: p.pid for n, p in launcher.processes.procs.items()}
        self._pids["router"] = os.getpid()
        self._samples: list[tuple[float, dict[str, float | None]]] = []
        self._thread = threading.Thread(target=self._run, args=(launcher,), daemon=True)
        self._thread.start()

    def _run(self, launcher: Launcher) -> None:
        while any(launcher.processes.exit_code(n) is None for n in ("sim", "controller")):
            self._samples.append(
                (time.monotonic(), {n: cpu_seconds(p) for n, p in self._pids.items()})
            )
            time.sleep(0.05)

    def rates(self) -> Mapping[str, float]:
        """CPU seconds per second of each process, from a fifth into the run (start-up done)
        to its last sample with every process still running."""
        self._thread.join()
        whole = [(t, c) for t, c in self._samples if all(v is not None for v in c.values())]
        if len(whole) < 10:
            return {}
        (t0, c0), (t1, c1) = whole[len(whole) // 5], whole[-1]
        return {n: ((c1[n] or 0.0) - (c0[n] or 0.0)) / (t1 - t0) for n in c0}


def bench_recorder(n: int, payload: bytes, topic: str) -> tuple[float, int]:
    """Publish n payloads as fast as possible to a real recorder process.

    Returns (messages/s written, messages recorded). The rate is measured on the recording's
    own log times (when the recorder wrote each message), so the recorder's start-up and its
    quiet period at stop do not count; zero drops means all n are in the file.
    """
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    run_id = f"b{secrets.token_hex(3)}"
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run.mcap"
        router = Bus(BusConfig(run_id=run_id, mode="router", listen=(endpoint,)))
        seen = []
        router.watch_alive(lambda c, alive: seen.append((c, alive)))
        cmd = [sys.executable, "-m", "components.recorder", "--run-id", run_id, "--out", str(out),
               "--connect", endpoint]  # fmt: skip
        rec = subprocess.Popen(cmd, stderr=subprocess.DEVNULL)
        while ("recorder", True) not in seen:
            time.sleep(0.01)
        # A bulk producer: batched, not express (an express put flushes one TCP write per
        # message and caps the *publisher* at ~25,000 msg/s here; we measure the recorder).
        publisher = router.session.declare_publisher(
            router.cfg.key(topic), congestion_control=zenoh.CongestionControl.BLOCK, express=False
        )
        for _ in range(n):
            publisher.put(payload)
        rec.terminate()
        rec.wait()
        router.close()
        times = [m.log_time_ns for m in McapLog(out).iter_messages()]
    rate = (len(times) - 1) / ((times[-1] - times[0]) * 1e-9) if len(times) > 1 else 0.0
    return rate, len(times)


def main() -> None:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--ticks", type=int, default=4000)
    p.add_argument("--only", choices=("codec", "tick", "recorder"), default=None,
                   help="run only this part of the bench")  # fmt: skip
    p.add_argument("--split", action="store_true",
                   help="also print the CPU time per tick of each process")  # fmt: skip
    p.add_argument("--allow-cpu-idle", action="store_true",
                   help="let the CPUs idle deeply (the launcher holds them awake)")  # fmt: skip
    p.add_argument("--pong", nargs=2, metavar=("ENDPOINT", "RUN_ID"), help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.pong:
        run_pong(*args.pong)
        return
    if args.only in (None, "codec"):
        report_codec(args.runs)
    if args.only in (None, "tick"):
        report_tick(args.runs, args.ticks, args.split, awake=not args.allow_cpu_idle)
    if args.only in (None, "recorder"):
        report_recorder(args.runs)


def report_codec(runs: int) -> None:
    print(
        f"joint-state encode+decode (10 joints): {bench_codec(runs) * 1e6:.2f} µs median (goal ≤ 5)"
    )


def report_tick(runs: int, ticks: int, split: bool = False, awake: bool = True) -> None:
    cpu: list[dict[str, float]] | None = [] if split else None
    alone_s, recorded_s, plain_s = [], [], []
    for _ in range(runs):  # interleaved: the three figures see the same machine
        plain_s.append(bench_plain_round_trip(ticks, awake))
        alone_s.append(bench_tick_two_processes(ticks, awake))
        recorded_s.append(bench_tick_round_trip(1, ticks, cpu, awake))
    plain = statistics.median(plain_s)
    print(
        f"barrier tick round trip sim->controller->sim, the two processes alone: "
        f"{statistics.median(alone_s) * 1e6:.0f} µs median of {runs} runs of {ticks} ticks "
        f"(goal ≤ 150); tick / plain {_median_ratio(alone_s, plain_s):.2f}"
    )
    print(
        f"  the same in a recorded run (recorder subscribed to every key): "
        f"{statistics.median(recorded_s) * 1e6:.0f} µs; tick / plain "
        f"{_median_ratio(recorded_s, plain_s):.2f}"
    )
    print(
        f"  plain Zenoh round trip between two processes, same session settings: "
        f"{plain * 1e6:.0f} µs median (ratios: medians of the runs' ratios)"
    )
    if cpu:
        names = sorted({n for run in cpu for n in run})
        per_process = {n: statistics.median(run[n] for run in cpu if n in run) for n in names}
        shares = ", ".join(f"{n} {s * 1e6:.0f}" for n, s in per_process.items())
        print(f"  CPU time per tick, µs (median of runs, middle of each run): {shares}")


def _median_ratio(a: list[float], b: list[float]) -> float:
    return statistics.median(x / y for x, y in zip(a, b, strict=True))


def report_recorder(runs: int) -> None:
    small = bs.encode(tiago_joint_state())
    rates = [bench_recorder(100_000, small, "sim/joint_state") for _ in range(runs)]
    print(
        f"recorder, {len(small)} B messages: {statistics.median(r for r, _ in rates):,.0f} msg/s "
        f"median; recorded {[c for _, c in rates]} of 100000 (goal ≥ 100,000/s, zero drops)"
    )
    rng = np.random.default_rng(0)
    image = bs.CameraImage(
        header=bs.Header(stamp_ns=0, seq=0, source="sim"),
        camera="head",
        frame="xtion_rgb_optical_frame",
        encoding="rgb8",
        width_px=640,
        height_px=480,
        intrinsics=bs.CameraIntrinsics(fx_px=500.0, fy_px=500.0, cx_px=319.5, cy_px=239.5),
        pixels=bs.from_numpy(rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)),
    )
    big = bs.encode(image)
    rates = [bench_recorder(1000, big, "sim/image") for _ in range(runs)]
    mbps = statistics.median(r for r, _ in rates) * len(big) / 1e6
    print(
        f"recorder, 640x480 rgb images ({len(big) / 1e6:.2f} MB): {mbps:,.0f} MB/s median; "
        f"recorded {[c for _, c in rates]} of 1000 (goal ≥ 300 MB/s, zero drops)"
    )


if __name__ == "__main__":
    main()
