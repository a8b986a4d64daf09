"""Comparing a replayed component's outputs with the recorded ones, (key, seq) by (key, seq).

Outputs are matched on (topic, header seq): the `Stepper` numbers them exactly as live. Each
pair is byte-compared; a differing pair is walked field by field (`replay_diff`) to find the
first differing field. The first divergence is the one of the earliest step (and, within a
step, the earliest output; the step trace comes last).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any, NamedTuple

from components.runtime.replay_diff import FieldDiff, first_difference


class Divergence(NamedTuple):
    """Where the replay first differs from the recording.

    Attributes:
        key: Topic of the message (relative to the run).
        seq: Its header seq.
        stamp_ns: Its header stamp (simulation time).
        step: Index of the step that produced (or should have produced) it.
        path: First differing field (``(message)`` if a message is absent on one side).
        recorded: Recorded value (``(absent)`` if the recording has no such message).
        new: Replayed value (``(absent)`` if the replay did not produce it).
    """

    key: str
    seq: int
    stamp_ns: int
    step: int
    path: str
    recorded: Any
    new: Any


class _Pending(NamedTuple):
    payload: bytes
    stamp_ns: int
    order: tuple[int, int]


@dataclass
class Comparison:
    """Accumulates the comparison of one replay."""

    atol: float = 0.0
    identical: Counter[str] = field(default_factory=Counter)
    differing: Counter[str] = field(default_factory=Counter)
    unverified: Counter[str] = field(default_factory=Counter)
    first: Divergence | None = None
    _recorded: dict[tuple[str, int], _Pending] = field(default_factory=dict)
    _new: dict[tuple[str, int], _Pending] = field(default_factory=dict)
    _expected: dict[tuple[str, int], tuple[int, int]] = field(default_factory=dict)
    _unseen: set[tuple[str, int]] = field(default_factory=set)
    _first_position: int = 0

    @property
    def is_identical(self) -> bool:
        return not self.differing

    def expect(self, step: int, refs: list[tuple[str, int]]) -> None:
        """The recorded trace of `step` says it produced these (topic, seq), in this order."""
        for position, ref in enumerate(refs):
            self._expected[ref] = (step, position)
            self._unseen.add(ref)

    def add_recorded(self, topic: str, seq: int, payload: bytes, stamp_ns: int) -> None:
        """A recorded output (or step trace) of the swapped component."""
        self._unseen.discard((topic, seq))
        new = self._new.pop((topic, seq), None)
        order = self._expected.get((topic, seq), (1 << 62, 0))
        if new is None:
            self._recorded[(topic, seq)] = _Pending(payload, stamp_ns, order)
        else:
            self._compare(topic, seq, _Pending(payload, stamp_ns, order), new)

    @property
    def waiting(self) -> bool:
        """Replayed outputs wait for their recorded counterpart, or outputs listed in the
        recorded traces have not been read yet."""
        return bool(self._new) or bool(self._unseen)

    def add_new(self, step: int, position: int, topic: str, seq: int, payload: bytes,
                stamp_ns: int) -> None:  # fmt: skip
        """An output of the replayed step `step` (the step trace with the last position)."""
        new = _Pending(payload, stamp_ns, (step, position))
        recorded = self._recorded.pop((topic, seq), None)
        if recorded is None:
            self._new[(topic, seq)] = new
        else:
            self._compare(topic, seq, recorded, new)

    def _compare(self, topic: str, seq: int, recorded: _Pending, new: _Pending) -> None:
        diff = first_difference(recorded.payload, new.payload, self.atol)
        if diff is None:
            self.identical[topic] += 1
        else:
            self._diverged(topic, seq, new.stamp_ns, new.order, diff)

    def _diverged(
        self, topic: str, seq: int, stamp_ns: int, order: tuple[int, int], diff: FieldDiff
    ) -> None:
        self.differing[topic] += 1
        if self.first is None or order < (self.first.step, self._first_position):
            self.first = Divergence(topic, seq, stamp_ns, order[0], *diff)
            self._first_position = order[1]

    def finish(self, replayed_steps: int) -> None:
        """Account for the messages left without a counterpart.

        A replayed output the recording lacks is a divergence, unless the recorded trace
        lists it (then the recorder lost it, or the file was cut: it cannot be checked). A
        recorded output of a replayed step that the replay did not produce is a divergence;
        recorded outputs of steps that were not replayed are not checked.
        """
        for (topic, seq), new in sorted(self._new.items(), key=lambda kv: kv[1].order):
            if (topic, seq) in self._expected:
                self.unverified[topic] += 1
            else:
                diff = FieldDiff("(message)", "(absent)", "(present)")
                self._diverged(topic, seq, new.stamp_ns, new.order, diff)
        for (topic, seq), rec in sorted(self._recorded.items(), key=lambda kv: kv[1].order):
            if rec.order[0] < replayed_steps:
                diff = FieldDiff("(message)", "(present)", "(absent)")
                self._diverged(topic, seq, rec.stamp_ns, rec.order, diff)
            else:
                self.unverified[topic] += 1
        self._new.clear()
        self._recorded.clear()

    def keys(self) -> list[str]:
        return sorted({*self.identical, *self.differing, *self.unverified})
