"""The live runner: one component in its own process, on Zenoh, under the tick barrier.

It decodes samples into the input buffer, runs every tick whose barrier is satisfied (or one
step per message for an event-driven component), publishes the stamped outputs and the step
trace, and counts everything. Each input has a Zenoh FIFO that the main thread empties itself;
when nothing is waiting it blocks on the input the next tick waits for (no callback thread and
no hand-off between threads: in lockstep, every hop costs the round trip a wake-up). A
malformed message is logged, counted, published as a fault and dropped; the component keeps
running. SIGINT/SIGTERM stop it cleanly (exit 0); an exception inside `step` publishes a fault
and exits non-zero.
"""

from __future__ import annotations

import logging
import signal
import threading
import time
from dataclasses import dataclass
from typing import Any

from bus_schemas import (
    ComponentStats,
    Fault,
    Header,
    Message,
    SchemaError,
    decode,
    encode,
    tag_of,
    types_of,
)
from components.runtime.barrier import InputBuffer
from components.runtime.bus import Bus, BusConfig, TopicQueue
from components.runtime.contract import Component
from components.runtime.counters import Counters
from components.runtime.seeding import component_seed
from components.runtime.stepping import Stepper

log = logging.getLogger(__name__)
_POLL_S = 0.05
# An event-driven component with several inputs waits on none of them in particular: it looks
# at all of them this often.
_IDLE_POLL_S = 0.001
# Before closing, let the transmission queue drain: the last outputs and stats of a stopped
# component should reach the recorder.
_LINGER_S = 0.2


class _Interrupted(Exception):
    """Raised by the stop signal handler to end a blocking wait for a message."""


@dataclass(frozen=True)
class RunSettings:
    """How a component process runs.

    Attributes:
        bus: Where the run's traffic goes.
        seed: The run seed (the component's own seed is derived from it and its name).
        wait_for: Components whose liveliness must be seen before the first step (so nothing
            is published before its subscribers exist).
        until_ns: Stop (exit 0) after the tick at this simulation time; None: run until told.
        startup_timeout_s: How long to wait for `wait_for` before giving up (exit 3).
    """

    bus: BusConfig
    seed: int = 0
    wait_for: tuple[str, ...] = ()
    until_ns: int | None = None
    startup_timeout_s: float = 60.0


class LiveRunner:
    """Runs one component until stopped."""

    def __init__(self, component: Component[Any], settings: RunSettings) -> None:
        self.component = component
        self.settings = settings
        self.spec = component.spec
        self.name = self.spec.name
        self.stepper = Stepper(component)
        self.counters = Counters()
        self.buffer = InputBuffer(self.spec.inputs)
        self._queues: dict[str, TopicQueue] = {}
        self._keys = {t: settings.bus.key(t) for t in self.spec.inputs}
        self._types = {t: types_of(t) for t in self.spec.inputs}
        self._waiting = False  # blocked in `TopicQueue.take` (see `_take_interruptible`)
        self._stop = threading.Event()
        self._alive: set[str] = set()
        self._alive_changed = threading.Condition()
        self._last_stamp_ns = 0

    def request_stop(self, *_: object) -> None:
        self._stop.set()
        if self._waiting:  # the handler runs inside the blocking take: end it
            raise _Interrupted

    def run(self) -> int:
        """Run until stopped; returns the process exit code."""
        signal.signal(signal.SIGTERM, self.request_stop)
        signal.signal(signal.SIGINT, self.request_stop)
        bus = Bus(self.settings.bus)
        try:
            self._declare(bus)
            if not self._wait_for_peers():
                return 3
            return self._loop(bus)
        finally:
            bus.close(linger_s=_LINGER_S)

    def _declare(self, bus: Bus) -> None:
        self._pub = {t: bus.publisher(t) for t in self.spec.outputs}
        for noun in ("fault", "stats"):
            self._pub[f"{self.name}/{noun}"] = bus.publisher(f"{self.name}/{noun}")
        # Not express: no peer waits for a trace to step (see `_step`).
        self._pub[self.stepper.trace_topic] = bus.publisher(self.stepper.trace_topic, False)
        # one FIFO per input, emptied by this thread: no callback thread hands samples over
        self._queues = {t: bus.topic_queue(t) for t in self.spec.inputs}
        bus.watch_alive(self._on_alive)
        bus.declare_alive(self.name)

    def _on_alive(self, component: str, alive: bool) -> None:
        with self._alive_changed:
            (self._alive.add if alive else self._alive.discard)(component)
            self._alive_changed.notify_all()

    def _wait_for_peers(self) -> bool:
        deadline = time.monotonic() + self.settings.startup_timeout_s
        with self._alive_changed:
            while not set(self.settings.wait_for) <= self._alive:
                left = deadline - time.monotonic()
                if left <= 0 or self._stop.is_set():
                    missing = sorted(set(self.settings.wait_for) - self._alive)
                    log.error("%s: gave up waiting for %s", self.name, missing)
                    return False
                self._alive_changed.wait(min(left, _POLL_S))
        return True

    def _loop(self, bus: Bus) -> int:
        state = self.component.initial_state(component_seed(self.settings.seed, self.name))
        next_tick = 0
        try:
            while not self._stop.is_set():
                if self.spec.period_ns > 0:
                    state, next_tick = self._run_ready_ticks(state, next_tick)
                    if self._done(next_tick - self.spec.period_ns):
                        break
                if not self._receive(next_tick):
                    continue
                if self.spec.period_ns == 0:
                    for item in self.buffer.take_all():
                        state = self._step(state, [item], item[1].header.stamp_ns)
        except Exception as exc:  # unexpected errors end the process, loudly
            log.exception("%s: step failed", self.name)
            self._publish_fault("internal_error", "", f"{type(exc).__name__}: {exc}")
            self._publish_stats()
            return 1
        self._publish_stats()
        log.info(
            "%s stopped after %d steps; %s", self.name, self.stepper.steps, self.counters.summary()
        )
        return 0

    def _done(self, last_tick: int) -> bool:
        until = self.settings.until_ns
        return until is not None and last_tick >= until

    def _run_ready_ticks(self, state: Any, next_tick: int) -> tuple[Any, int]:
        while not self._stop.is_set() and not self.buffer.waiting_for(next_tick):
            state = self._step(state, self.buffer.take(next_tick), next_tick)
            if self._done(next_tick):
                return state, next_tick + self.spec.period_ns
            next_tick += self.spec.period_ns
        return state, next_tick

    def _receive(self, next_tick: int) -> bool:
        """Decode every payload waiting, first waiting for one if none is; False if none came."""
        if self._drain():
            return True
        queue = self._awaited(next_tick)
        if queue is None:
            # not `self._stop.wait`: the stop handler sets that event, and would deadlock on
            # its lock if it ran while this thread held it
            time.sleep(_IDLE_POLL_S)
            return self._drain() > 0
        payload = self._take_blocking(queue)
        if payload is None:
            return False
        self._accept(queue.topic, payload)
        self._drain()
        return True

    def _drain(self) -> int:
        """Decode every payload waiting on any input; returns how many there were."""
        count = 0
        for topic, queue in self._queues.items():
            payload = queue.try_take()
            while payload is not None:
                self._accept(topic, payload)
                count += 1
                payload = queue.try_take()
        return count

    def _awaited(self, next_tick: int) -> TopicQueue | None:
        """The input the component cannot go on without: the first one keeping the next tick
        from running, or an event-driven component's only input. None: no single one."""
        if self.spec.period_ns > 0:
            missing = self.buffer.waiting_for(next_tick)
            return self._queues[missing[0]] if missing else None
        return next(iter(self._queues.values())) if len(self._queues) == 1 else None

    def _take_blocking(self, queue: TopicQueue) -> bytes | None:
        """Block for the next payload of an input; None if a stop signal came first."""
        try:
            return self._take_interruptible(queue)
        except _Interrupted:
            return None

    def _take_interruptible(self, queue: TopicQueue) -> bytes | None:
        # The stop handler raises only while `_waiting` is set, i.e. inside this function, so
        # `_Interrupted` always reaches `_take_blocking`.
        self._waiting = True
        try:
            return None if self._stop.is_set() else queue.take()
        finally:
            self._waiting = False

    def _accept(self, topic: str, payload: bytes) -> None:
        self.counters.received(topic)
        try:
            key = self._keys[topic]
            message = decode(payload, key=key)
            if not isinstance(message, self._types[topic]):
                allowed = [t.__name__ for t in self._types[topic]]
                raise SchemaError(key, tag_of(type(message)), "", f"{topic!r} carries {allowed}")
        except SchemaError as exc:
            self.counters.rejected(topic)
            log.warning("%s: dropped a message: %s", self.name, exc)
            self._publish_fault("rejected_message", topic, str(exc))
            return
        self.counters.decoded(topic)
        self.buffer.add(topic, message)

    def _step(self, state: Any, inbox: list[tuple[str, Message]], now_ns: int) -> Any:
        result = self.stepper.run(state, inbox, now_ns)
        self._last_stamp_ns = now_ns
        # The outputs go first (express): they are what a peer waits for. The trace follows,
        # batched, to the recorder (and launcher) only: sent express too it cost the round trip
        # a link write and a wake-up of the sending thread, before or after the outputs'.
        for topic, message in result.published:
            self._pub[topic](encode(message))
            self.counters.published(topic)
        self._pub[self.stepper.trace_topic](encode(result.trace))
        return result.state

    def _publish_fault(self, kind: str, topic: str, detail: str) -> None:
        topic_key = f"{self.name}/fault"
        fault = Fault(
            header=Header(stamp_ns=self._last_stamp_ns, seq=0, source=""),
            component=self.name,
            kind=kind,
            key=topic,
            message=detail[:2000],
        )
        self._pub[topic_key](encode(self.stepper.stamp_output(topic_key, fault)))

    def _publish_stats(self) -> None:
        topic = f"{self.name}/stats"
        stats = ComponentStats(
            header=Header(stamp_ns=self._last_stamp_ns, seq=0, source=""),
            component=self.name,
            steps=self.stepper.steps,
            keys=self.counters.snapshot(),
        )
        self._pub[topic](encode(self.stepper.stamp_output(topic, stats)))
