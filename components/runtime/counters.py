"""Per-key counters of a running component: received, decoded, rejected, published."""

from __future__ import annotations

from collections import defaultdict

from bus_schemas import KeyCounters


class Counters:
    """Mutable counters owned by the runtime (never by a component's logic)."""

    def __init__(self) -> None:
        self._counts: defaultdict[str, list[int]] = defaultdict(lambda: [0, 0, 0, 0])

    def received(self, topic: str) -> None:
        self._counts[topic][0] += 1

    def decoded(self, topic: str) -> None:
        self._counts[topic][1] += 1

    def rejected(self, topic: str) -> None:
        self._counts[topic][2] += 1

    def published(self, topic: str) -> None:
        self._counts[topic][3] += 1

    def snapshot(self) -> tuple[KeyCounters, ...]:
        return tuple(
            KeyCounters(key=k, received=c[0], decoded=c[1], rejected=c[2], published=c[3])
            for k, c in sorted(self._counts.items())
        )

    def summary(self) -> str:
        return "; ".join(
            f"{k}: recv {c.received} ok {c.decoded} rejected {c.rejected} pub {c.published}"
            for k, c in ((k.key, k) for k in self.snapshot())
        )
