"""`Bus.latest` keeps only the newest payload of a topic; the launcher's watch polls it."""

from __future__ import annotations

import secrets
import threading
import time
from collections.abc import Callable, Iterator

import pytest

from bus_schemas import Header, StepTrace, encode
from components.runtime.bus import Bus, BusConfig, TopicQueue
from orchestrator.launch import RunWatch
from orchestrator.launcher import free_port

TIMEOUT_S = 5.0


@pytest.fixture
def buses() -> Iterator[tuple[Bus, Bus]]:
    """A router and a peer of one run on a loopback port of their own, multicast off."""
    run_id = f"t{secrets.token_hex(4)}"
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = Bus(BusConfig(run_id=run_id, mode="router", listen=(endpoint,)))
    peer = Bus(BusConfig(run_id=run_id, connect=(endpoint,)))
    try:
        yield router, peer
    finally:
        peer.close()
        router.close()


def _until(source: TopicQueue, wanted: bytes) -> list[bytes]:
    """Every payload `source` gives until `wanted` (bounded by TIMEOUT_S)."""
    seen: list[bytes] = []
    deadline = time.monotonic() + TIMEOUT_S
    while (not seen or seen[-1] != wanted) and time.monotonic() < deadline:
        payload = source.try_take()
        if payload is not None:
            seen.append(payload)
    return seen


def _matched_publisher(peer: Bus, topic: str) -> Callable[[bytes], None]:
    """A publisher of the peer on `topic`, returned once it has a matching subscriber (the
    router's declarations reach the peer some time after the sessions meet)."""
    matched = threading.Event()
    publisher = peer.session.declare_publisher(peer.cfg.key(topic))
    listener = publisher.declare_matching_listener(
        lambda status: matched.set() if status.matching else None
    )
    status = publisher.matching_status  # the stub says bool: it is a MatchingStatus
    if status.matching:  # pyright: ignore[reportAttributeAccessIssue]
        matched.set()
    assert matched.wait(TIMEOUT_S), f"no subscriber ever matched {topic}"
    listener.undeclare()
    return publisher.put  # pyright: ignore[reportUnknownMemberType]


def test_latest_keeps_only_the_newest_payload(buses: tuple[Bus, Bus]) -> None:
    router, peer = buses
    latest = router.latest("x/data")
    witness = router.topic_queue("x/data")  # every payload, to know when all have come
    publish = _matched_publisher(peer, "x/data")
    payloads = [f"p{i}".encode() for i in range(100)]
    for payload in payloads:
        publish(payload)
    received = [witness.take() for _ in payloads]
    assert received == payloads
    seen = _until(latest, payloads[-1])
    assert seen and seen[-1] == payloads[-1]
    # a ring of one: what came before the last one was dropped (at most one older payload
    # was taken before the last arrived)
    assert len(seen) <= 2, seen
    assert latest.try_take() is None


def test_the_watch_polls_the_newest_trace_of_each_component(buses: tuple[Bus, Bus]) -> None:
    router, peer = buses
    watch = RunWatch()
    watch.trace_sources = [router.latest(f"{c}/step_trace") for c in ("sim", "controller")]
    publishers = {c: _matched_publisher(peer, f"{c}/step_trace") for c in ("sim", "controller")}
    last = {"sim": 0, "controller": 0}
    for tick in range(50):
        for component, publish in publishers.items():
            now_ns = tick * 5_000_000 - (5_000_000 if component == "controller" else 0)
            publish(encode(StepTrace(Header(now_ns, tick, component), now_ns)))
            last[component] = now_ns
    deadline = time.monotonic() + TIMEOUT_S
    while watch.last_tick_ns() != last and time.monotonic() < deadline:
        watch.poll_traces()
    assert watch.last_tick_ns() == last
    watch.last_progress -= 61.0
    assert watch.check_stall(timeout_s=60.0)
    assert watch.stalled.startswith("controller stopped answering")
