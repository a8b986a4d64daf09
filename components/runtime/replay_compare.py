"""Comparing a replayed component's outputs with the recorded ones, (key, seq) by (key, seq).

Outputs are matched on (topic, header seq): the `Stepper` numbers them exactly as live. Each
pair is byte-compared; only a differing pair is decoded and walked field by field
(`replay_diff`) to find the first differing field (or to find it equal within `atol`). The
first divergence is the one of the earliest step (and, within a step, the earliest output; the
step trace comes last).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Final, NamedTuple

from components.runtime.replay_diff import FieldDiff, first_difference


class NewOutput(NamedTuple):
    """One message the replayed step produced (its step trace included, last)."""

    topic: str
    tag: str
    payload: bytes
    stamp_ns: int
    seq: int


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


# (payload, stamp_ns, (step, position)) of a message waiting for its counterpart: a plain
# tuple, built for every output of every step (a NamedTuple's Python __new__ costs 2-3 times it)
_Pending = tuple[bytes, int, tuple[int, int]]


_UNLISTED: Final = (1 << 62, 0)  # the order of a recorded output no replayed trace lists


def _by_order(item: tuple[tuple[str, int], _Pending]) -> tuple[int, int]:
    return item[1][2]


@dataclass
class Comparison:
    """Accumulates the comparison of one replay."""

    atol: float = 0.0
    # lambdas rather than bare `Counter`/`dict`/`set`, so the type checker infers the item types
    identical: Counter[str] = field(default_factory=lambda: Counter())
    differing: Counter[str] = field(default_factory=lambda: Counter())
    unverified: Counter[str] = field(default_factory=lambda: Counter())
    first: Divergence | None = None
    _recorded: dict[tuple[str, int], _Pending] = field(default_factory=lambda: {})
    _new: dict[tuple[str, int], _Pending] = field(default_factory=lambda: {})
    _expected: dict[tuple[str, int], tuple[int, int]] = field(default_factory=lambda: {})
    _unseen: set[tuple[str, int]] = field(default_factory=lambda: set())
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
        key = (topic, seq)
        self._unseen.discard(key)
        new = self._new.pop(key, None)
        if new is None:
            self._recorded[key] = (payload, stamp_ns, self._expected.get(key, _UNLISTED))
        elif new[0] == payload:  # the common case: nothing to decode
            self.identical[topic] += 1
        else:
            self._compare(topic, seq, payload, new)

    @property
    def waiting(self) -> bool:
        """Replayed outputs wait for their recorded counterpart, or outputs listed in the
        recorded traces have not been read yet."""
        return bool(self._new) or bool(self._unseen)

    def add_new(self, step: int, position: int, topic: str, seq: int, payload: bytes,
                stamp_ns: int) -> None:  # fmt: skip
        """An output of the replayed step `step` (the step trace with the last position)."""
        self.add_new_outputs(step, [NewOutput(topic, "", payload, stamp_ns, seq)], position)

    def add_new_outputs(self, step: int, outputs: Sequence[NewOutput], first: int = 0) -> None:
        """The outputs of the replayed step `step`, in order (the step trace last); the
        first one at position `first` in the step."""
        recorded_of, identical = self._recorded.pop, self.identical
        for position, (topic, _, payload, stamp_ns, seq) in enumerate(outputs, first):
            recorded = recorded_of((topic, seq), None)
            if recorded is None:
                self._new[(topic, seq)] = (payload, stamp_ns, (step, position))
            elif recorded[0] == payload:  # the common case: nothing to decode
                identical[topic] += 1
            else:
                self._compare(topic, seq, recorded[0], (payload, stamp_ns, (step, position)))

    def _compare(self, topic: str, seq: int, recorded: bytes, new: _Pending) -> None:
        payload, stamp_ns, order = new
        diff = first_difference(recorded, payload, self.atol)
        if diff is None:
            self.identical[topic] += 1
        else:
            self._diverged(topic, seq, stamp_ns, order, diff)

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
        for (topic, seq), (_, stamp_ns, order) in sorted(self._new.items(), key=_by_order):
            if (topic, seq) in self._expected:
                self.unverified[topic] += 1
            else:
                diff = FieldDiff("(message)", "(absent)", "(present)")
                self._diverged(topic, seq, stamp_ns, order, diff)
        for (topic, seq), (_, stamp_ns, order) in sorted(self._recorded.items(), key=_by_order):
            if order[0] < replayed_steps:
                diff = FieldDiff("(message)", "(present)", "(absent)")
                self._diverged(topic, seq, stamp_ns, order, diff)
            else:
                self.unverified[topic] += 1
        self._new.clear()
        self._recorded.clear()

    def keys(self) -> list[str]:
        return sorted({*self.identical, *self.differing, *self.unverified})
