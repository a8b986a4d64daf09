"""Start a run: router, recorder, then every process of the launch graph; watch them; stop.

Every component process is ``python -m components.runtime --component ...``: no launch code
per component. The launcher's own Zenoh session is the run's router on loopback; components
join it as peers (and find each other through it), with multicast scouting off.
"""

from __future__ import annotations

import json
import logging
import socket
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from components.runtime.bus import Bus, BusConfig
from orchestrator.cpu_latency import CpuWakeLatency
from orchestrator.graph import LaunchGraph
from orchestrator.processes import ProcessSet

log = logging.getLogger(__name__)


class LaunchError(Exception):
    """A run that could not start (a process died at start, liveliness never came)."""


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class RunPlan:
    """What to launch."""

    graph: LaunchGraph
    run_id: str
    out_dir: Path
    seed: int = 0
    metadata: Mapping[str, str] = field(default_factory=dict)
    config_overrides: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    until_ns: int | None = None
    hold_cpus_awake: bool = True  # see `cpu_latency.CpuWakeLatency`
    record: bool = True  # False: no recorder (the bus bench's tick between two processes alone)


class Launcher:
    """A running system. Use as a context manager: leaving it stops everything."""

    def __init__(self, plan: RunPlan, on_death: Callable[[str], None] | None = None) -> None:
        self.plan = plan
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        self.bus_config = BusConfig(run_id=plan.run_id, mode="router", listen=(self.endpoint,))
        self.processes = ProcessSet(plan.out_dir / "logs")
        self.alive: set[str] = set()
        self.deaths: list[tuple[str, float]] = []
        self._changed = threading.Condition()
        self._on_death = on_death
        self._stopping = False
        self._cpus_awake = CpuWakeLatency(0)
        self.bus: Bus | None = None

    def _on_alive(self, component: str, alive: bool) -> None:
        with self._changed:
            if alive:
                self.alive.add(component)
            else:
                self.alive.discard(component)
                if not self._stopping:
                    self.deaths.append((component, time.monotonic()))
            self._changed.notify_all()
        if not alive and not self._stopping and self._on_death is not None:
            self._on_death(component)

    def wait_alive(self, names: list[str], timeout_s: float) -> None:
        """Block until every named component's token is seen. Raises LaunchError."""
        deadline = time.monotonic() + timeout_s
        with self._changed:
            while not set(names) <= self.alive:
                dead = [
                    n
                    for n in names
                    if n in self.processes.procs and self.processes.exit_code(n) is not None
                ]
                if dead or time.monotonic() > deadline:
                    missing = sorted(set(names) - self.alive)
                    tails = "\n".join(f"--- {n} ---\n{self.processes.log_tail(n)}" for n in missing)
                    raise LaunchError(f"components never came alive: {missing}\n{tails}")
                self._changed.wait(0.05)

    def effective_config(self, name: str) -> dict[str, Any]:
        """A process's config: the graph's, with the run's overrides on top."""
        entry = self.plan.graph.entry(name)
        return {**entry.config, **self.plan.config_overrides.get(name, {})}

    def recording_metadata(self) -> dict[str, str]:
        """The run's metadata record: what replay needs to rebuild every component."""
        processes = {
            p.name: {"component": p.component, "config": self.effective_config(p.name),
                     "replay": p.replay}
            for p in self.plan.graph.processes
        }  # fmt: skip
        return {**self.plan.metadata, "run_id": self.plan.run_id, "seed": str(self.plan.seed),
                "processes": json.dumps(processes, sort_keys=True)}  # fmt: skip

    def _component_argv(self, name: str) -> list[str]:
        entry = self.plan.graph.entry(name)
        config = self.effective_config(name)
        argv = [
            "-m",
            "components.runtime",
            "--component",
            entry.component,
            "--config",
            json.dumps(config),
            "--run-id",
            self.plan.run_id,
            "--seed",
            str(self.plan.seed),
            "--connect",
            self.endpoint,
            "--listen",
            "tcp/127.0.0.1:0",
            "--wait-for",
            ",".join([*self._infrastructure(), *self.plan.graph.names()]),
        ]
        if self.plan.until_ns is not None:
            argv += ["--until-ns", str(self.plan.until_ns)]
        return argv

    def _infrastructure(self) -> list[str]:
        """The processes the launcher starts before the graph's."""
        return ["recorder"] if self.plan.record else []

    def start(self) -> None:
        """Router, recorder, components; returns when every token is seen."""
        self.start_infrastructure()
        self.start_components()

    @property
    def recording(self) -> Path:
        return self.plan.out_dir / "run.mcap"

    def start_infrastructure(self) -> None:
        """The router (this process's session) and the recorder."""
        if self.plan.hold_cpus_awake:
            self._cpus_awake.hold()
        self.bus = Bus(self.bus_config)
        self.bus.watch_alive(self._on_alive)
        if not self.plan.record:
            return
        argv = ["-m", "components.recorder", "--run-id", self.plan.run_id,
                "--out", str(self.recording), "--connect", self.endpoint,
                "--metadata", json.dumps(self.recording_metadata())]  # fmt: skip
        self.processes.spawn("recorder", argv)
        self.wait_alive(["recorder"], timeout_s=30)

    def start_components(self) -> None:
        """Every process of the graph; returns when all their tokens are seen."""
        for name in self.plan.graph.names():
            self.processes.spawn(name, self._component_argv(name))
        self.wait_alive(self.plan.graph.names(), timeout_s=120)

    def wait_exit(self, names: list[str], timeout_s: float) -> dict[str, int | None]:
        """Wait for the named processes to exit by themselves (e.g. with `until_ns`)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and any(
            self.processes.exit_code(n) is None for n in names
        ):
            time.sleep(0.02)
        return {n: self.processes.exit_code(n) for n in names}

    def stop(self) -> dict[str, int]:
        """Stop the components, then the recorder (so it records everything), then the router."""
        with self._changed:
            self._stopping = True
        codes = self.processes.stop(self.plan.graph.names())
        codes.update(self.processes.stop(self._infrastructure()))
        if self.bus is not None:
            self.bus.close()
            self.bus = None
        self._cpus_awake.release()
        return codes

    def __enter__(self) -> Launcher:
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
