"""The Zenoh layer: sessions, publishers, subscribers and liveliness. The only zenoh user.

Default set-up (DESIGN §4.5): peer mode on loopback, multicast scouting off, explicit
endpoints chosen by the launcher; router mode and ``--connect`` for several hosts. Control
traffic uses congestion control BLOCK (DROP loses messages under load, which would stall the
barrier); bulk images get a lower priority so they never delay a control message.

Each process runs all of Zenoh on one thread (`ONE_THREAD_RUNTIME`): in lockstep every message
is a chain of wake-ups, and Zenoh's default of five runtimes (sending, receiving, accepting,
network, application) adds hand-offs between its own threads to each. So a subscriber callback
runs on the thread that also sends: it must neither block nor publish.
"""

from __future__ import annotations

import json
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, cast

import zenoh

from bus_schemas import DEFAULT_PREFIX, key_of, topic_of

Mode = Literal["peer", "client", "router"]
BULK_TOPICS = frozenset({"sim/image"})
ALIVE = "_alive"
# Every Zenoh runtime handed over to the application runtime, which has one worker thread (RON
# syntax of the ZENOH_RUNTIME variable, read when the process opens its first session). Measured
# with `python bench/bus.py`, old and new interleaved: the tick of a recorded run 218 -> 168 us,
# recorder throughput unchanged. A ZENOH_RUNTIME set by the user wins.
ONE_THREAD_RUNTIME = (
    "(rx: (handover: app), tx: (handover: app), acc: (handover: app), net: (handover: app))"
)


@dataclass(frozen=True)
class BusConfig:
    """Where a run's traffic goes.

    Attributes:
        run_id: Namespaces every key of the run.
        prefix: First chunk of every key.
        mode: Zenoh session mode.
        listen: Endpoints to listen on, e.g. ``tcp/127.0.0.1:7447``.
        connect: Endpoints to connect to (the launcher's router, or another host).
        multicast_scouting: Off by default: runs are hermetic.
    """

    run_id: str
    prefix: str = DEFAULT_PREFIX
    mode: Mode = "peer"
    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    multicast_scouting: bool = False

    def key(self, topic: str) -> str:
        return key_of(self.prefix, self.run_id, topic)

    def topic(self, key: str) -> str:
        return topic_of(self.prefix, self.run_id, key)


def zenoh_config(cfg: BusConfig) -> zenoh.Config:
    """The Zenoh configuration of a `BusConfig`."""
    conf = zenoh.Config()
    settings = {
        "mode": cfg.mode,
        "scouting/multicast/enabled": cfg.multicast_scouting,
        "listen/endpoints": list(cfg.listen),
        "connect/endpoints": list(cfg.connect),
    }
    for key, value in settings.items():
        conf.insert_json5(key, json.dumps(value))  # pyright: ignore[reportUnknownMemberType]
    return conf


_INIT_PROCESS = threading.Lock()
_process_initialised = False


def _init_zenoh_process() -> None:
    """Zenoh's process-wide settings, before the first session: log level and runtime."""
    global _process_initialised
    with _INIT_PROCESS:
        if not _process_initialised:
            os.environ.setdefault("ZENOH_RUNTIME", ONE_THREAD_RUNTIME)
            zenoh.init_log_from_env_or("error")  # pyright: ignore[reportUnknownMemberType]
            _process_initialised = True


class SampleQueue:
    """Samples of a FIFO subscriber as (topic, payload)."""

    def __init__(
        self, subscriber: zenoh.Subscriber[zenoh.handlers.Handler[zenoh.Sample]], prefix_length: int
    ) -> None:
        self._sub = subscriber
        self._cut = prefix_length

    def drain(self, handle: Callable[[str, bytes], None], limit: int) -> int:
        """Pass up to `limit` waiting samples to `handle(topic, payload)`; returns how many.
        (One loop here instead of a call and a tuple per sample: the recorder's hot path.)"""
        recv, cut = self._sub.try_recv, self._cut
        for n in range(limit):
            sample = recv()
            if sample is None:
                return n
            handle(str(sample.key_expr)[cut:], sample.payload.to_bytes())
        return limit


class TopicQueue:
    """Payloads of one topic, waiting in a Zenoh-side FIFO that the caller's own thread empties:
    no Python callback thread, so one thread hand-off less per message than `Bus.subscribe`."""

    def __init__(
        self, subscriber: zenoh.Subscriber[zenoh.handlers.Handler[zenoh.Sample]], topic: str
    ) -> None:
        self._sub = subscriber
        self.topic = topic

    def try_take(self) -> bytes | None:
        """The oldest waiting payload, or None if none is waiting."""
        sample = self._sub.try_recv()
        return None if sample is None else sample.payload.to_bytes()

    def take(self) -> bytes:
        """Block until a payload arrives. The wait runs the process's signal handlers: one that
        raises ends it with that exception."""
        return self._sub.recv().payload.to_bytes()


class Bus:
    """An open Zenoh session scoped to one run."""

    def __init__(self, cfg: BusConfig) -> None:
        _init_zenoh_process()
        self.cfg = cfg
        self.session = zenoh.open(zenoh_config(cfg))
        self._entities: list[object] = []

    def publisher(self, topic: str, express: bool = True) -> Callable[[bytes], None]:
        """A function that publishes payloads on a topic of the run.

        Args:
            express: Send each payload at once (what a peer waits for). False: it joins the
                link's current batch, which leaves with the next express message or as soon as
                the sending thread gets to it (bulk topics are never express).
        """
        bulk = topic in BULK_TOPICS
        pub = self.session.declare_publisher(
            self.cfg.key(topic),
            congestion_control=zenoh.CongestionControl.BLOCK,
            priority=zenoh.Priority.DATA_LOW if bulk else zenoh.Priority.REAL_TIME,
            express=express and not bulk,
        )
        self._entities.append(pub)
        # the bound method itself (no wrapper on the hot path); zenoh's stub has no return type
        return cast("Callable[[bytes], None]", pub.put)  # pyright: ignore[reportUnknownMemberType]

    def subscribe(self, topic_pattern: str, callback: Callable[[str, bytes], None]) -> None:
        """Call `callback(topic, payload)` for every sample on keys matching the pattern
        (relative to the run, e.g. ``sim/joint_state`` or ``**``). Runs on the Zenoh thread:
        it must not block or publish (see the module docstring)."""

        def on_sample(sample: zenoh.Sample) -> None:
            callback(self.cfg.topic(str(sample.key_expr)), sample.payload.to_bytes())

        self._entities.append(
            self.session.declare_subscriber(self.cfg.key(topic_pattern), on_sample)
        )

    def subscribe_queue(self, topic_pattern: str, capacity: int = 65536) -> SampleQueue:
        """A subscriber whose samples wait in a Zenoh-side FIFO (no Python callback thread, so
        no GIL contention: what a high-rate consumer such as the recorder wants). A full FIFO
        blocks the transport (back-pressure), it never drops."""
        sub = self.session.declare_subscriber(
            self.cfg.key(topic_pattern), zenoh.handlers.FifoChannel(capacity)
        )
        self._entities.append(sub)
        return SampleQueue(sub, len(self.cfg.key("")))

    def topic_queue(self, topic: str, capacity: int = 65536) -> TopicQueue:
        """A FIFO subscriber on one topic of the run. A full FIFO blocks the transport
        (back-pressure), it never drops."""
        sub = self.session.declare_subscriber(
            self.cfg.key(topic), zenoh.handlers.FifoChannel(capacity)
        )
        self._entities.append(sub)
        return TopicQueue(sub, topic)

    def latest(self, topic: str) -> TopicQueue:
        """One topic of the run whose queue keeps only the newest payload (Zenoh drops the
        older ones: a ring of one), so a watcher that looks now and then runs no Python per
        sample; `TopicQueue.try_take` gives it, or None if none came since the last look."""
        sub = self.session.declare_subscriber(self.cfg.key(topic), zenoh.handlers.RingChannel(1))
        self._entities.append(sub)
        return TopicQueue(sub, topic)

    def declare_alive(self, component: str) -> None:
        """Declare this component's liveliness token (gone when the process dies)."""
        self._entities.append(
            self.session.liveliness().declare_token(self.cfg.key(f"{ALIVE}/{component}"))
        )

    def watch_alive(self, callback: Callable[[str, bool], None]) -> None:
        """Call `callback(component, alive)` when a token of the run appears or disappears
        (with the tokens that already exist reported first)."""

        def on_token(sample: zenoh.Sample) -> None:
            component = str(sample.key_expr).rsplit("/", 1)[-1]
            callback(component, sample.kind == zenoh.SampleKind.PUT)

        self._entities.append(
            self.session.liveliness().declare_subscriber(
                self.cfg.key(f"{ALIVE}/*"), on_token, history=True
            )
        )

    def close(self, linger_s: float = 0.0) -> None:
        """Undeclare everything and close the session.

        Args:
            linger_s: Wait this long first, so that what was just published leaves the
                transmission queue (closing the session drops what is still queued).
        """
        if linger_s > 0:
            time.sleep(linger_s)
        for entity in reversed(self._entities):
            undeclare = getattr(entity, "undeclare", None)
            if undeclare is not None:
                undeclare()
        self._entities.clear()
        self.session.close()  # pyright: ignore[reportUnknownMemberType]  # stub: no return type
