"""``python -m orchestrator launch SCENARIO``: the whole system, one run, one MCAP file.

Starts the recorder and every process of the launch graph, lets the FSM ask for the plan and
run its parts, watches liveliness (a dead component fails the run, naming it), stops
everything cleanly (also on Ctrl-C), then evaluates the recording into ``summary.json``.
"""

from __future__ import annotations

import json
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from bus_schemas import FsmState, Plan, decode
from components.runtime.bus import TopicQueue
from components.scenario import load_scenario
from orchestrator.evaluation import evaluate_recording, format_table
from orchestrator.graph import DEFAULT_GRAPH, LaunchGraph, ProcessEntry, load_graph
from orchestrator.launcher import Launcher, RunPlan
from orchestrator.overrides import merge, parse_sets, substitute_scenario
from orchestrator.progress import ProgressBar
from orchestrator.run_ids import new_run_dir

FINAL_STATES = ("done", "failed", "aborted")


@dataclass
class LaunchOptions:
    """What the user asked for on the command line."""

    scenario: Path
    seed: int = 0
    open_loop: bool = False
    out: Path | None = None
    sets: Sequence[str] = ()
    graph: Path = DEFAULT_GRAPH
    wall_timeout_s: float = 3600.0
    stall_timeout_s: float = 60.0
    rerun: bool = False
    command_line: str = ""


@dataclass
class RunWatch:
    """What the launcher sees of the run while it goes: FSM states and deaths."""

    state: str = "init"
    part: int = -1
    finished: threading.Event = field(default_factory=threading.Event)
    dead: list[str] = field(default_factory=list)
    stalled: str = ""
    progress: ProgressBar = field(default_factory=lambda: ProgressBar(sys.stderr))
    last_progress: float = field(default_factory=time.monotonic)
    # each component's last step trace, decoded only to name a laggard: decoding ~800
    # traces a simulated second cost the launcher a tenth of a core
    last_trace: dict[str, tuple[str, bytes]] = field(default_factory=dict)
    # where the newest trace of each component waits (`poll_traces`)
    trace_sources: list[TopicQueue] = field(default_factory=list)

    def on_trace(self, topic: str, payload: bytes) -> None:
        self.last_trace[topic.split("/", 1)[0]] = (topic, payload)
        self.last_progress = time.monotonic()

    def poll_traces(self) -> None:
        """Take the newest trace of each component from `trace_sources`. (Looked at now and
        then, not a callback per trace: ~600 a simulated second kept a thread of the
        launcher busy.)"""
        for source in self.trace_sources:
            payload = source.try_take()
            if payload is not None:
                self.on_trace(source.topic, payload)

    def last_tick_ns(self) -> dict[str, int]:
        """The tick of each component's last step."""
        return {
            component: getattr(decode(payload, key=topic), "now_ns", 0)
            for component, (topic, payload) in self.last_trace.items()
        }

    def check_stall(self, timeout_s: float) -> bool:
        """True (and names the laggard) when no component has stepped for `timeout_s`: a
        component that stopped answering keeps its liveliness token but stalls the barrier."""
        if time.monotonic() - self.last_progress < timeout_s:
            return False
        ticking = {c: t for c, t in self.last_tick_ns().items() if c != "planner"}
        laggard = min(ticking, key=lambda c: ticking[c]) if ticking else "planner"
        self.stalled = f"{laggard} stopped answering (no step for {timeout_s:.0f} s)"
        return True

    def on_state(self, topic: str, payload: bytes) -> None:
        msg = decode(payload, key=topic)
        if not isinstance(msg, FsmState):
            return
        self.state, self.part = msg.state, msg.part_index
        self.progress.on_state(msg, time.monotonic())
        if msg.state in FINAL_STATES:
            self.finished.set()

    def on_plan(self, topic: str, payload: bytes) -> None:
        msg = decode(payload, key=topic)
        if isinstance(msg, Plan):
            self.progress.on_plan(msg.parts)

    def on_death(self, component: str) -> None:
        self.dead.append(component)
        self.finished.set()


def process_configs(graph: LaunchGraph, opts: LaunchOptions) -> dict[str, dict[str, Any]]:
    """Every process's config: graph + scenario + seed + open loop + ``--set``."""
    sets = parse_sets(opts.sets, graph)
    configs: dict[str, dict[str, Any]] = {}
    for entry in graph.processes:
        config = substitute_scenario(entry.config, str(opts.scenario))
        if entry.name == "fsm":
            config = merge(config, {"plan_seed": opts.seed, "fsm": {"open_loop": opts.open_loop}})
        if entry.name == "controller":
            config = {**config, "open_loop": opts.open_loop}
        configs[entry.name] = merge(config, sets.get(entry.name, {}))
    return configs


def with_viewer(graph: LaunchGraph, opts: LaunchOptions, out: Path) -> LaunchGraph:
    """The graph plus the live Rerun sink (`launch --rerun`): a viewer window when there is
    a display, else ``DIR/live.rrd`` to open later."""
    mode = "spawn" if os.environ.get("DISPLAY") else "save"
    config = {"scenario": str(opts.scenario), "mode": mode, "save_path": str(out / "live.rrd")}
    entry = ProcessEntry("viz", "components.viz.component:Viz", config)
    return replace(graph, processes=(*graph.processes, entry))


def launch(opts: LaunchOptions, on_started: Callable[[Launcher], None] | None = None) -> int:
    """Run the system once; returns 0 iff the task succeeded.

    Args:
        opts: The command line's options.
        on_started: Called (in its own thread) once every component is alive: tests use it
            to inject traffic or kill a component.
    """
    scenario = load_scenario(opts.scenario)
    graph = load_graph(opts.graph)
    run_id, out = new_run_dir(opts.out)
    if opts.rerun:
        graph = with_viewer(graph, opts, out)
    metadata = {
        "scenario": opts.scenario.read_text(),
        "scenario_path": str(opts.scenario),
        "command": opts.command_line,
        "open_loop": str(opts.open_loop),
    }
    plan = RunPlan(graph=graph, run_id=run_id, out_dir=out, seed=opts.seed,
                   config_overrides=process_configs(graph, opts), metadata=metadata)  # fmt: skip
    watch = RunWatch()
    started = time.monotonic()
    outcome = "finished"
    launcher = Launcher(plan, on_death=watch.on_death)
    try:
        launcher.start_infrastructure()
        assert launcher.bus is not None
        launcher.bus.subscribe("fsm/state", watch.on_state)
        launcher.bus.subscribe("planner/plan", watch.on_plan)
        watch.trace_sources = [launcher.bus.latest(f"{n}/step_trace") for n in graph.names()]
        launcher.start_components()
        print(f"run {run_id}: all components alive, planning...", file=sys.stderr)
        if on_started is not None:
            threading.Thread(target=on_started, args=(launcher,), daemon=True).start()
        outcome = _wait(watch, opts, started)
    except KeyboardInterrupt:
        outcome = "aborted by the user (Ctrl-C)"
    finally:
        launcher.stop()
    wall = time.monotonic() - started
    return _report(opts, scenario, launcher, watch, outcome, wall, out)


def _wait(watch: RunWatch, opts: LaunchOptions, started: float) -> str:
    watch.last_progress = time.monotonic()
    while not watch.finished.wait(0.5):
        if time.monotonic() - started > opts.wall_timeout_s:
            return "wall-clock timeout"
        watch.poll_traces()
        if watch.check_stall(opts.stall_timeout_s):
            return watch.stalled
    return "finished"


def _report(opts, scenario, launcher, watch, outcome, wall, out) -> int:  # type: ignore[no-untyped-def]
    watch.progress.close()
    evaluation = evaluate_recording(launcher.recording, scenario)
    if watch.dead:
        evaluation.success = False
        evaluation.failure = f"component died: {', '.join(watch.dead)}"
    elif outcome != "finished":
        evaluation.success = False
        evaluation.failure = outcome
    summary = {**evaluation.to_json(), "run_id": launcher.plan.run_id, "seed": opts.seed,
               "open_loop": opts.open_loop, "wall_time_s": wall,
               "real_time_factor": evaluation.sim_time_s / wall if wall > 0 else 0.0,
               "recording": str(launcher.recording)}  # fmt: skip
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=str) + "\n")
    print(format_table(evaluation))
    print(
        f"sim {evaluation.sim_time_s:.1f} s in {wall:.1f} s wall (real-time factor "
        f"{summary['real_time_factor']:.2f}); recording {launcher.recording}; "
        f"summary {out / 'summary.json'}"
    )
    return 0 if evaluation.success else 1
