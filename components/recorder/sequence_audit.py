"""Per-key message counts and sequence gaps per publisher: proof that nothing was dropped."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field


@dataclass
class SequenceAudit:
    """Counts messages per key and the seq numbers missing per (key, source)."""

    counts: Counter[str] = field(default_factory=Counter)
    gaps: Counter[tuple[str, str]] = field(default_factory=Counter)
    _next: dict[tuple[str, str], int] = field(default_factory=dict)

    def observe(self, key: str, source: str, seq: int) -> None:
        self.counts[key] += 1
        # A publisher's first seq is 0: a first message with a higher seq means messages
        # sent before the recorder heard them.
        publisher = (key, source)
        expected = self._next.get(publisher, 0)
        if seq >= expected:  # (a late or repeated seq moves nothing)
            if seq > expected:
                self.gaps[publisher] += seq - expected
            self._next[publisher] = seq + 1

    def total_gaps(self) -> int:
        return sum(self.gaps.values())

    def report(self) -> str:
        """A table of counts and gaps, one line per key."""
        lines = [f"{'key':40} {'messages':>9} {'missing':>8}"]
        for key in sorted(self.counts):
            missing = sum(n for (k, _), n in self.gaps.items() if k == key)
            lines.append(f"{key:40} {self.counts[key]:>9} {missing:>8}")
        lines.append(f"total: {sum(self.counts.values())} messages, {self.total_gaps()} missing")
        return "\n".join(lines)
