"""Whole-system determinism (DESIGN §4.3): do two recordings hold the same payloads per key?

Two launches of one scenario with one seed must give byte-identical payloads on every key, in
order. MCAP log times (receive times) and the run id are not payloads and are ignored. Two
things legitimately differ and are handled explicitly:

- The tail. A launch stops its processes once the FSM is final, and how many more ticks each
  one ran by then depends on wall-clock timing. So on each key the shorter run's messages must
  be a prefix of the longer run's, and both runs must hold the same number of messages
  stamped up to ``horizon_ns`` (default: the FSM's final state in the shorter run, minus a
  margin covering every pipeline lag).
- ``*/stats``: counters of the process (steps run before it was stopped, messages received),
  not outputs of the run; ignored by default.

Example:
    result = compare_recordings(Path("a/run.mcap"), Path("b/run.mcap"))
    assert result.identical, result.describe()
"""

from __future__ import annotations

import fnmatch
import hashlib
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

from bus_schemas import FsmState, SchemaError, decode
from components.recorder.reader import McapLog
from components.runtime.replay_diff import first_difference

IGNORED = ("*/stats",)
TAIL_MARGIN_NS = 1_000_000_000
FINAL_FSM_STATES = ("done", "failed", "aborted")


class _Digest(NamedTuple):
    stamp_ns: int
    digest: bytes


# A dataclass, not a NamedTuple: a field named `index` would shadow tuple.index.
@dataclass(frozen=True)
class KeyDifference:
    """The first difference on one key.

    Attributes:
        key: Topic (relative to the run).
        index: Position of the message on that key (0-based, recording order).
        stamp_ns: Its header stamp in the first recording (-1 if absent there).
        detail: What differs (a field path with both values, or a count).
    """

    key: str
    index: int
    stamp_ns: int
    detail: str


@dataclass
class RunComparison:
    """The result of `compare_recordings`.

    Attributes:
        horizon_ns: Messages stamped at or before this must be present in both runs.
        compared: Key -> messages compared (the common prefix).
        differences: The first difference of every key that differs, by key.
        ignored: Keys skipped (patterns of `IGNORED` or the caller's).
    """

    horizon_ns: int
    # lambdas rather than bare `dict`/`list`, so the type checker infers the item types
    compared: dict[str, int] = field(default_factory=lambda: {})
    differences: list[KeyDifference] = field(default_factory=lambda: [])
    ignored: list[str] = field(default_factory=lambda: [])

    @property
    def identical(self) -> bool:
        return not self.differences

    def describe(self) -> str:
        """A human-readable summary: the verdict, then every differing key."""
        total = sum(self.compared.values())
        head = "identical" if self.identical else f"DIFFER on {len(self.differences)} keys"
        lines = [f"{head}: {total} messages on {len(self.compared)} keys compared "
                 f"(horizon {self.horizon_ns / 1e9:.3f} s)"]  # fmt: skip
        lines += [
            f"  {d.key}[{d.index}] stamp {d.stamp_ns} ns: {d.detail}" for d in self.differences
        ]
        return "\n".join(lines)


def _digests(log: McapLog, ignore: Sequence[str]) -> tuple[dict[str, list[_Digest]], int]:
    """Per key, (stamp, payload digest) in recording order; and the FSM's final stamp."""
    per_key: dict[str, list[_Digest]] = defaultdict(list)
    final_ns = -1
    for m in log.iter_messages():
        if any(fnmatch.fnmatchcase(m.topic, p) for p in ignore):
            continue
        digest = hashlib.blake2b(m.payload, digest_size=16).digest()
        per_key[m.topic].append(_Digest(m.publish_time_ns, digest))
        if final_ns < 0 and m.topic == "fsm/state":
            final_ns = _final_stamp(m.payload, m.topic)
    return per_key, final_ns


def _final_stamp(payload: bytes, topic: str) -> int:
    try:
        msg = decode(payload, key=topic)
    except SchemaError:
        return -1
    if isinstance(msg, FsmState) and msg.state in FINAL_FSM_STATES:
        return msg.header.stamp_ns
    return -1


def _payload(log: McapLog, key: str, index: int) -> bytes:
    for i, m in enumerate(log.iter_messages([key])):
        if i == index:
            return m.payload
    raise IndexError(f"{log.path}: {key} has no message {index}")


def _first_field(a: McapLog, b: McapLog, key: str, index: int) -> str:
    diff = first_difference(_payload(a, key, index), _payload(b, key, index))
    if diff is None:  # different bytes that decode equal (cannot happen: canonical)
        return "payload bytes differ"
    return f"field {diff.path or '(message)'}: {_short(diff.recorded)} vs {_short(diff.new)}"


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 120 else text[:117] + "..."


def compare_recordings(
    first: Path,
    second: Path,
    *,
    horizon_ns: int | None = None,
    ignore: Sequence[str] = IGNORED,
) -> RunComparison:
    """Compare the payloads of two recordings key by key (see the module docstring).

    Args:
        first: A recording.
        second: Another recording of the same scenario and seed.
        horizon_ns: Messages stamped at or before this must be in both runs (ns of sim time);
            None: the FSM's final state of the earlier-ending run minus `TAIL_MARGIN_NS`
            (or the last common stamp if neither FSM got final).
        ignore: fnmatch patterns of keys to skip.

    Raises:
        RecordingError: If a file is not a readable recording.
    """
    log_a, log_b = McapLog(Path(first)), McapLog(Path(second))
    (keys_a, final_a), (keys_b, final_b) = _digests(log_a, ignore), _digests(log_b, ignore)
    if horizon_ns is None:
        finals = [f for f in (final_a, final_b) if f >= 0]
        horizon_ns = (min(finals) - TAIL_MARGIN_NS) if finals else _last_common(keys_a, keys_b)
    result = RunComparison(horizon_ns=horizon_ns, ignored=list(ignore))
    for key in sorted({*keys_a, *keys_b}):
        a, b = keys_a.get(key, []), keys_b.get(key, [])
        common = min(len(a), len(b))
        result.compared[key] = common
        mismatch = next((i for i in range(common) if a[i] != b[i]), None)
        if mismatch is not None:
            detail = _first_field(log_a, log_b, key, mismatch)
            result.differences.append(KeyDifference(key, mismatch, a[mismatch].stamp_ns, detail))
            continue
        due_a = sum(1 for d in a if d.stamp_ns <= horizon_ns)
        due_b = sum(1 for d in b if d.stamp_ns <= horizon_ns)
        if due_a != due_b:
            detail = f"{due_a} vs {due_b} messages stamped <= the horizon"
            stamp = (a if common < len(a) else b)[common].stamp_ns
            result.differences.append(KeyDifference(key, common, stamp, detail))
    return result


def _last_common(a: dict[str, list[_Digest]], b: dict[str, list[_Digest]]) -> int:
    ends = [min(a[k][-1].stamp_ns, b[k][-1].stamp_ns) for k in a.keys() & b.keys() if a[k] and b[k]]
    return min(ends) - TAIL_MARGIN_NS if ends else 0
