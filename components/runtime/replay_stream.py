"""One streaming pass over a recording: rebuild each step's inbox from the step traces, run it
(in-process or on a live process), compare the outputs and write the new file.

Only the swapped component's input topics are buffered, each message until the step that
consumed it has run; recorded outputs wait for their replayed counterpart. Nothing else is
kept (images of topics the component does not read are skipped, or copied through when a new
file is written).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol

from bus_schemas import SchemaError, StepTrace, decode
from components.recorder.reader import McapLog, RecordedMessage
from components.runtime.replay_compare import Comparison
from components.runtime.replay_config import ReplayError
from components.runtime.replay_read import iter_wanted
from components.runtime.replay_writer import ReplayWriter


class NewOutput(NamedTuple):
    """One message the replayed step produced (its step trace included, last)."""

    topic: str
    tag: str
    payload: bytes
    stamp_ns: int
    seq: int


class StepExecutor(Protocol):
    """Runs the swapped component's steps: in this process, or as a live process."""

    def run_step(
        self, index: int, trace: StepTrace, inbox: Sequence[RecordedMessage]
    ) -> list[NewOutput]: ...


@dataclass(frozen=True)
class Topics:
    """The swapped component's topics."""

    name: str
    inputs: frozenset[str]
    outputs: frozenset[str]

    @property
    def trace(self) -> str:
        return f"{self.name}/step_trace"

    @property
    def replaced(self) -> frozenset[str]:
        return self.outputs | {self.trace}


class _Step(NamedTuple):
    trace: StepTrace
    log_time_ns: int


@dataclass
class StreamOutcome:
    """What the pass did: steps replayed, traces found, why it stopped early (if so), and
    how many recorded steps lie after the requested end (`until_ns`) and were not run."""

    steps: int = 0
    traces: int = 0
    stalled: str = ""
    beyond_until: int = 0


class ReplayStream:
    """The pass itself. Call `run` once."""

    def __init__(
        self,
        log: McapLog,
        topics: Topics,
        executor: StepExecutor,
        comparison: Comparison,
        writer: ReplayWriter | None = None,
        until_ns: int | None = None,
    ) -> None:
        """`until_ns`: run only the steps of ticks at or before it (sim time, ns); None: all."""
        self.log = log
        self.until_ns = until_ns
        self.topics = topics
        self.executor = executor
        self.comparison = comparison
        self.writer = writer
        self._inputs: dict[tuple[str, int], RecordedMessage] = {}
        self._pending: deque[_Step] = deque()
        self._latest: dict[str, int] = {}
        self.outcome = StreamOutcome()

    def run(self) -> StreamOutcome:
        """Stream the recording once; returns the outcome (the comparison is filled in)."""
        t = self.topics
        wanted = None if self.writer is not None else t.inputs | t.replaced
        for message in iter_wanted(self.log, wanted):
            if self.writer is not None and message.topic not in t.replaced:
                self._copy(message)
            if self._route(message):
                self._advance()
            if self._finished_early():
                break
        if self._pending and not self.outcome.stalled:
            self.outcome.stalled = self._why_stalled(self._pending[0].trace)
        self.comparison.finish(self.outcome.steps)
        return self.outcome

    def _route(self, message: RecordedMessage) -> bool:
        """Take one recorded message of the swapped component's topics; False if not one."""
        t = self.topics
        if message.topic == t.trace:
            self._add_trace(message)
        elif message.topic in t.inputs:
            if not self.outcome.stalled and not self.outcome.beyond_until:
                self._inputs[(message.topic, message.sequence)] = message
                self._latest[message.topic] = message.sequence
            return True
        elif message.topic not in t.outputs:
            return False
        if not self._after_until(message.publish_time_ns):  # later: not replayed, not kept
            self.comparison.add_recorded(
                message.topic, message.sequence, message.payload, message.publish_time_ns
            )
        return True

    def _after_until(self, stamp_ns: int) -> bool:
        return self.until_ns is not None and stamp_ns > self.until_ns

    def _finished_early(self) -> bool:
        """Past `until_ns` with every replayed step run and matched: the rest is not needed
        (unless the whole file is being rewritten)."""
        return (
            self.writer is None
            and self.outcome.beyond_until > 0
            and not self._pending
            and not self.comparison.waiting
        )

    def _copy(self, m: RecordedMessage) -> None:
        assert self.writer is not None
        self.writer.write(
            m.topic,
            m.schema if m.schema != "unknown" else "",
            m.payload,
            log_time_ns=m.log_time_ns,
            publish_time_ns=m.publish_time_ns,
            sequence=m.sequence,
        )

    def _add_trace(self, m: RecordedMessage) -> None:
        if self.outcome.stalled:
            self.outcome.traces += 1
            return
        try:
            trace = decode(m.payload, key=m.topic, expected=StepTrace)
        except SchemaError as exc:
            raise ReplayError(f"cannot read a step trace of the recording: {exc}") from None
        assert isinstance(trace, StepTrace)
        if self.outcome.beyond_until or self._after_until(trace.now_ns):
            self.outcome.beyond_until += 1  # steps run in trace order: all later ones too
            self.outcome.traces += 1
            return
        expected = self.outcome.traces
        if trace.header.seq != expected:
            raise ReplayError(
                f"{m.topic}: step trace seq {trace.header.seq} where {expected} was due: the "
                "recording lost step traces, so the component's state cannot be rebuilt"
            )
        for ref in trace.consumed:
            if ref.key not in self.topics.inputs:
                raise ReplayError(
                    f"{m.topic} seq {expected}: step consumed {ref.key!r}, which the current "
                    f"{self.topics.name} does not declare as an input "
                    f"(inputs: {sorted(self.topics.inputs)})"
                )
        self.comparison.expect(expected, [(r.key, r.seq) for r in trace.produced])
        self._pending.append(_Step(trace, m.log_time_ns))
        self.outcome.traces += 1

    def _advance(self) -> None:
        while self._pending:
            step = self._pending[0]
            refs = [(r.key, r.seq) for r in step.trace.consumed]
            if not all(ref in self._inputs for ref in refs):
                if self._lost(refs):
                    self.outcome.stalled = self._why_stalled(step.trace)
                    self._inputs.clear()  # stop buffering: no later step can run
                    self._pending.clear()
                return
            self._pending.popleft()
            inbox = [self._inputs.pop(ref) for ref in refs]
            index = self.outcome.steps
            outputs = self.executor.run_step(index, step.trace, inbox)
            self.outcome.steps += 1
            for position, out in enumerate(outputs):
                self.comparison.add_new(
                    index, position, out.topic, out.seq, out.payload, out.stamp_ns
                )
                if self.writer is not None:
                    self.writer.write(
                        out.topic,
                        out.tag,
                        out.payload,
                        log_time_ns=step.log_time_ns,
                        publish_time_ns=out.stamp_ns,
                        sequence=out.seq,
                    )

    def _lost(self, refs: list[tuple[str, int]]) -> bool:
        """A missing input is lost for good once a later seq of its topic was read (each
        publisher's messages reach the recorder in order)."""
        return any(
            ref not in self._inputs and ref[1] < self._latest.get(ref[0], -1) for ref in refs
        )

    def _why_stalled(self, trace: StepTrace) -> str:
        missing = [
            f"{r.key} seq {r.seq}" for r in trace.consumed if (r.key, r.seq) not in self._inputs
        ]
        return (
            f"step {self.outcome.steps} (tick {trace.now_ns} ns) consumed "
            f"{', '.join(missing)}, which the recording does not hold; the replay stops there"
        )
