"""The foundation demo: recorder + two real component processes on one run, then `info`."""

from __future__ import annotations

import time
from pathlib import Path

from orchestrator.graph import DEMO_GRAPH, load_graph
from orchestrator.launcher import Launcher, RunPlan
from orchestrator.recording_info import describe, format_info
from orchestrator.run_ids import new_run_dir


def run_demo(out_dir: Path | None = None, seconds: float = 2.0, seed: int = 0) -> Path:
    """Run the demo graph for `seconds` of simulation time; returns the recording's path."""
    graph = load_graph(DEMO_GRAPH)
    run_id, out = new_run_dir(out_dir)
    plan = RunPlan(
        graph=graph,
        run_id=run_id,
        out_dir=out,
        seed=seed,
        metadata={
            "graph": str(DEMO_GRAPH.name),
            "seed": str(seed),
            "command": "python -m orchestrator demo",
        },
        until_ns=int(seconds * 1e9),
    )
    started = time.monotonic()
    with Launcher(plan) as launcher:
        codes = launcher.wait_exit(graph.names(), timeout_s=60 + 10 * seconds)
    print(f"run {run_id}: components exited with {codes} after {time.monotonic() - started:.2f} s")
    print(format_info(describe(out / "run.mcap")))
    return out / "run.mcap"
