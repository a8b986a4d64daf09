"""Replay overhead: time to replay the controller over a recording vs. the sum of its own
`step` times in the same replay (the rest is reading the MCAP, decoding, encoding, comparing).

    python bench/replay.py [--seconds 10] [--runs 5] [--recording RUN.mcap]

With --recording (a real run of the system, e.g. a full deburring run), it replays that run's
real controller and reports the overhead against the sum of the controller's own step times
(the issue's benchmark). Without it, it records the demo system (one-joint sim + P
controller) for --seconds of simulation time first; the demo controller's step is a few
microseconds, so that ratio is dominated by the fixed per-step cost, and a second figure adds
a synthetic 150 µs of work per step (the real controller's tick goal, bench/controller.py).
Goal (issue): overhead <= 20 %. Prints medians over the runs (the machine is shared: noisy).
"""

from __future__ import annotations

import argparse
import secrets
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from components.runtime.replay import (  # noqa: E402
    InProcessExecutor,
    build_swapped,
    open_log,
    replay_component,
    resolve_process,
)
from orchestrator.graph import DEMO_GRAPH, load_graph  # noqa: E402
from orchestrator.launcher import Launcher, RunPlan  # noqa: E402


def record(seconds: float, out: Path) -> Path:
    plan = RunPlan(graph=load_graph(DEMO_GRAPH), run_id=f"bench{secrets.token_hex(3)}",
                   out_dir=out, seed=1, until_ns=int(seconds * 1e9))  # fmt: skip
    with Launcher(plan) as launcher:
        launcher.wait_exit(plan.graph.names(), timeout_s=60 + 10 * seconds)
    return launcher.recording


def timed_step(component: Any, extra_s: float) -> tuple[list[float], list[float]]:
    """Wrap the instance's `step` to time every call (and burn `extra_s` inside it): wall
    times and CPU times of this process (the latter less sensitive to a shared machine)."""
    times: list[float] = []
    cpu: list[float] = []
    step = component.step

    def wrapper(state: Any, inbox: Any, now_ns: int) -> Any:
        c0, t0 = time.process_time(), time.perf_counter()
        result = step(state, inbox, now_ns)
        while time.perf_counter() - t0 < extra_s:
            pass
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        return result

    component.step = wrapper
    return times, cpu


def one_run(path: Path, extra_s: float) -> tuple[float, float, int, float, float, float]:
    t_open = time.perf_counter()
    log = open_log(path)  # McapLog reads the file once to learn channels and metadata
    t_open = time.perf_counter() - t_open
    entry, seed = resolve_process(log, "controller", ())
    component = build_swapped(entry)
    times, cpu = timed_step(component, extra_s)
    c0, t0 = time.process_time(), time.perf_counter()
    comparison, stream = replay_component(log, component, InProcessExecutor(component, seed))
    total, total_cpu = time.perf_counter() - t0, time.process_time() - c0
    assert comparison.is_identical or extra_s > 0
    return total, sum(times), stream.outcome.steps, t_open, total_cpu, sum(cpu)


def report(path: Path, runs: int, extra_s: float, label: str) -> None:
    results = [one_run(path, extra_s) for _ in range(runs)]
    total = statistics.median(r[0] for r in results)
    steps_s = statistics.median(r[1] for r in results)
    n = results[0][2]
    opened = statistics.median(r[3] for r in results)
    cpu_total = statistics.median(r[4] for r in results)
    cpu_steps = statistics.median(r[5] for r in results)
    print(f"{label}: {n} steps; replay {total * 1e3:.1f} ms, component.step sum "
          f"{steps_s * 1e3:.1f} ms, overhead {(total - steps_s) / n * 1e6:.1f} µs/step = "
          f"{(total - steps_s) / steps_s * 100:.0f} % of the step time "
          f"(+ {opened * 1e3:.1f} ms opening the recording); in CPU time: overhead "
          f"{(cpu_total - cpu_steps) / cpu_steps * 100:.0f} %")  # fmt: skip


def main() -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--recording", type=Path, default=None)
    args = p.parse_args()
    if args.recording is not None:
        path = args.recording
        print(
            f"recording: {path} ({path.stat().st_size / 1e6:.0f} MB); medians of {args.runs} runs"
        )
        report(path, args.runs, 0.0, "controller of the recorded run")
        return 0
    with tempfile.TemporaryDirectory(prefix="bench-replay-") as tmp:
        path = record(args.seconds, Path(tmp))
        print(f"recording: {path.stat().st_size / 1e6:.2f} MB; medians of {args.runs} runs")
        report(path, args.runs, 0.0, "demo controller")
        report(path, args.runs, 150e-6, "controller + 150 µs synthetic work per step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
