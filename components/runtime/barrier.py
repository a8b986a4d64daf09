"""The tick barrier (DESIGN §4.3): when a tick may run, and exactly what its inbox holds.

Pure logic, no I/O. For a tick at time t, a barrier input with producer period P and lag L is
satisfied once a message stamped at or after ``floor((t - L) / P) * P`` has arrived (producers
publish one message per period, in order, so every earlier one has arrived too). The inbox of
tick t holds every buffered message stamped at or before ``t - L``, in canonical order, whatever
the input's policy. With this rule the inbox does not depend on arrival timing (for a latched
input: as long as its producer sends one message, like the plan of a run).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping

from bus_schemas import Message
from components.runtime.contract import InputSpec


def canonical_key(item: tuple[str, Message]) -> tuple[int, str, str, int]:
    """Sort key of an inbox entry: stamp, source, topic, seq."""
    topic, message = item
    h = message.header
    return (h.stamp_ns, h.source, topic, h.seq)


class InputBuffer:
    """Messages received and not yet consumed, per input topic."""

    def __init__(self, inputs: Mapping[str, InputSpec]) -> None:
        self._inputs = dict(inputs)
        self._pending: dict[str, deque[Message]] = {t: deque() for t in inputs}
        self._latest_stamp: dict[str, int] = {}

    def add(self, topic: str, message: Message) -> None:
        """Buffer a decoded message of an input topic."""
        self._pending[topic].append(message)
        stamp = message.header.stamp_ns
        self._latest_stamp[topic] = max(stamp, self._latest_stamp.get(topic, stamp))

    def waiting_for(self, now_ns: int) -> list[str]:
        """The inputs that keep tick `now_ns` from running (empty: it may run)."""
        missing: list[str] = []
        for topic, spec in self._inputs.items():
            if spec.policy == "barrier":
                due = now_ns - spec.lag_ns
                if due < 0:
                    continue
                required = (due // spec.period_ns) * spec.period_ns
                if self._latest_stamp.get(topic, -1) < required:
                    missing.append(topic)
            elif (
                spec.policy == "latched"
                and now_ns - spec.lag_ns >= 0
                and topic not in self._latest_stamp
            ):
                missing.append(topic)
        return missing

    def take(self, now_ns: int) -> list[tuple[str, Message]]:
        """Remove and return the inbox of tick `now_ns`, in canonical order."""
        inbox: list[tuple[str, Message]] = []
        for topic, spec in self._inputs.items():
            # Every policy takes only what is due (stamped at or before t - lag): a message
            # that arrived early waits for its tick, so the inbox does not depend on arrival
            # timing (a plan stamped 0 that arrives before tick 0 still goes to tick `lag`).
            pending = self._pending[topic]
            if not pending:
                continue
            limit = now_ns - spec.lag_ns
            due = [m for m in pending if m.header.stamp_ns <= limit]
            if len(due) < len(pending):
                self._pending[topic] = deque(m for m in pending if m.header.stamp_ns > limit)
            else:
                pending.clear()
            inbox.extend((topic, m) for m in due)
        inbox.sort(key=canonical_key)
        return inbox

    def take_all(self) -> list[tuple[str, Message]]:
        """Everything pending, in canonical order (event-driven components)."""
        inbox = [(t, m) for t, pending in self._pending.items() for m in pending]
        for pending in self._pending.values():
            pending.clear()
        inbox.sort(key=canonical_key)
        return inbox
