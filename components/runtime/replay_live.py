"""Live replay: the swapped component runs as a real process on Zenoh, fed by a player.

This process opens the run's router session on a free loopback port (as the launcher does),
starts ``python -m components.runtime --component ...`` with the recorded config and seed,
and, for each recorded step k, publishes the recorded inputs of step k and waits for the
component's step trace k and the outputs it lists before going on to k+1. That is exactly
lockstep, so the component's inboxes (and outputs) are those of the recording.
"""

from __future__ import annotations

import json
import queue
import secrets
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import msgspec

from bus_schemas import Header, StepTrace, decode
from components.recorder.reader import McapLog
from components.runtime.bus import Bus, BusConfig
from components.runtime.contract import Component
from components.runtime.replay_config import ProcessRecord, ReplayError, parse_run_record
from components.runtime.replay_read import Record
from components.runtime.replay_stream import NewOutput, ReadyStep

PLAYER = "replay_player"
_POLL_S = 0.05


class _Peek(msgspec.Struct):
    type: str
    header: Header


_PEEK = msgspec.msgpack.Decoder(_Peek)


class LiveExecutor:
    """Runs the swapped component as a real process; a context manager (stops it on exit)."""

    def __init__(
        self,
        record: ProcessRecord,
        log: McapLog,
        component: Component[Any],
        step_timeout_s: float = 60.0,
    ) -> None:
        from orchestrator.launcher import free_port  # the launcher's loopback conventions

        self.record = record
        self.name = record.name
        self.seed = parse_run_record(log.run_metadata(), str(log.path)).seed
        self.inputs = sorted(component.spec.inputs)
        self._barrier = {t for t, i in component.spec.inputs.items() if i.policy == "barrier"}
        self.step_timeout_s = step_timeout_s
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        self.bus_config = BusConfig(
            run_id=f"replay{secrets.token_hex(4)}", mode="router", listen=(self.endpoint,)
        )
        self._received: queue.SimpleQueue[tuple[str, bytes]] = queue.SimpleQueue()
        self._arrived: dict[tuple[str, int], tuple[str, bytes, int]] = {}
        self._alive = threading.Event()
        self._logs = tempfile.TemporaryDirectory(prefix="replay-live-")
        self._bus: Bus | None = None
        self._publish: dict[str, Callable[[bytes], None]] = {}
        self._procs: Any = None

    def __enter__(self) -> LiveExecutor:
        try:
            self.start()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def start(self) -> None:
        """Router session, subscriptions, the component process; returns once it is alive."""
        from orchestrator.processes import ProcessSet

        bus = self._bus = Bus(self.bus_config)
        self._publish = {t: bus.publisher(t) for t in self.inputs}
        bus.subscribe(f"{self.name}/**", lambda t, p: self._received.put((t, p)))
        bus.watch_alive(self._on_alive)
        bus.declare_alive(PLAYER)
        self._procs = ProcessSet(Path(self._logs.name))
        self._procs.spawn(self.name, self._argv())
        deadline = time.monotonic() + 120.0
        while not self._alive.wait(_POLL_S):
            if self._procs.exit_code(self.name) is not None or time.monotonic() > deadline:
                raise ReplayError(f"live {self.name} never came up:\n{self._tail()}")

    def _argv(self) -> list[str]:
        return ["-m", "components.runtime", "--component", self.record.component,
                "--config", json.dumps(dict(self.record.config)),
                "--run-id", self.bus_config.run_id, "--seed", str(self.seed),
                "--connect", self.endpoint, "--listen", "tcp/127.0.0.1:0",
                "--wait-for", PLAYER]  # fmt: skip

    def _on_alive(self, component: str, alive: bool) -> None:
        if component == self.name and alive:
            self._alive.set()

    def _tail(self) -> str:
        return f"--- {self.name} log ---\n{self._procs.log_tail(self.name, 25)}"

    def run_steps(self, steps: Sequence[ReadyStep]) -> Iterator[list[NewOutput]]:
        """Each step in turn (`run_step`)."""
        for step in steps:
            yield self.run_step(step.number, step.trace, step.inbox)

    def run_step(self, index: int, trace: StepTrace, inbox: Sequence[Record]) -> list[NewOutput]:
        """Publish step `index`'s recorded inputs; wait for the live step trace and outputs.

        Barrier inputs go last: they are what lets the tick run, so the async and latched
        inputs of the step are already there (on one priority; a bulk-priority input may
        still be overtaken, which the comparison would then show).
        """
        for topic, *_, payload in sorted(inbox, key=lambda r: r[0] in self._barrier):
            self._publish[topic](payload)
        trace_topic = f"{self.name}/step_trace"
        new_trace = self._wait_for(trace_topic, index, trace)
        assert isinstance(new_trace, StepTrace)
        outputs: list[NewOutput] = []
        for ref in new_trace.produced:
            tag, payload, stamp_ns = self._take(ref.key, ref.seq, trace)
            outputs.append(NewOutput(ref.key, tag, payload, stamp_ns, ref.seq))
        tag, payload, stamp_ns = self._take(trace_topic, index, trace)
        outputs.append(NewOutput(trace_topic, tag, payload, stamp_ns, index))
        return outputs

    def _wait_for(self, topic: str, seq: int, trace: StepTrace) -> object:
        self._pump_until(topic, seq, trace)
        return decode(self._arrived[(topic, seq)][1], key=topic)

    def _take(self, topic: str, seq: int, trace: StepTrace) -> tuple[str, bytes, int]:
        self._pump_until(topic, seq, trace)
        return self._arrived.pop((topic, seq))

    def _pump_until(self, topic: str, seq: int, trace: StepTrace) -> None:
        deadline = time.monotonic() + self.step_timeout_s
        while (topic, seq) not in self._arrived:
            try:
                t, payload = self._received.get(timeout=_POLL_S)
            except queue.Empty:
                if self._procs.exit_code(self.name) is not None:
                    raise ReplayError(
                        f"live {self.name} exited with {self._procs.exit_code(self.name)} "
                        f"waiting for {topic} seq {seq} (tick {trace.now_ns} ns)\n{self._tail()}"
                    ) from None
                if time.monotonic() > deadline:
                    raise ReplayError(
                        f"live {self.name}: no {topic} seq {seq} (tick {trace.now_ns} ns) "
                        f"within {self.step_timeout_s:.0f} s\n{self._tail()}"
                    ) from None
                continue
            try:
                peek = _PEEK.decode(payload)
            except (msgspec.DecodeError, msgspec.ValidationError):
                continue
            self._arrived[(t, peek.header.seq)] = (peek.type, payload, peek.header.stamp_ns)

    def close(self) -> None:
        """Stop the component (SIGTERM), close the session, remove the logs."""
        if self._procs is not None:
            self._procs.stop([self.name])
            self._procs = None
        if self._bus is not None:
            self._bus.close()
            self._bus = None
        self._logs.cleanup()
