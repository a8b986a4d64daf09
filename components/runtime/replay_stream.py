"""One streaming pass over a recording: rebuild each step's inbox from the step traces, run it
(in-process or on a live process), compare the outputs and write the new file.

Only the swapped component's input topics are buffered, each message until the step that
consumed it has run; recorded outputs wait for their replayed counterpart. Nothing else is
kept (images of topics the component does not read are skipped, or copied through when a new
file is written).

The pass costs a few tens of µs per step of Python on top of the component's own step (the
issue's goal is 20 % of a controller tick), so the per-message path is kept short: one
handler per topic looked up in a dict, the inbox references of a step computed once from its
trace, and recorded payloads compared as bytes (decoded only if they differ).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol

from bus_schemas import SchemaError, StepTrace, decode
from components.recorder.reader import McapLog, RecordedMessage
from components.runtime.replay_compare import Comparison, NewOutput
from components.runtime.replay_config import ReplayError
from components.runtime.replay_read import iter_wanted
from components.runtime.replay_writer import ReplayWriter

__all__ = ["NewOutput", "ReplayStream", "StepExecutor", "StreamOutcome", "Topics"]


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
    refs: list[tuple[str, int]]  # (key, seq) of the consumed messages, in inbox order


@dataclass
class StreamOutcome:
    """What the pass did: steps replayed, traces found, why it stopped early (if so), and
    how many recorded steps lie after the requested end (`until_ns`) and were not run."""

    steps: int = 0
    traces: int = 0
    stalled: str = ""
    beyond_until: int = 0


def _read_ahead(
    messages: Iterator[RecordedMessage], most: int = 256, most_bytes: int = 1 << 20
) -> Iterator[list[RecordedMessage]]:
    """The messages in runs of up to `most` (and about `most_bytes` of payload): reading a run
    at once keeps the reader's code and data in the CPU caches, which a component's step
    between two messages evicts (measured on a deburring run: reading cost ~25 % less)."""
    batch: list[RecordedMessage] = []
    size = 0
    for m in messages:
        batch.append(m)
        size += len(m.payload)
        if len(batch) >= most or size >= most_bytes:
            yield batch
            batch, size = [], 0
    if batch:
        yield batch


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
        self._trace_topic = topics.trace
        self.outcome = StreamOutcome()

    def run(self) -> StreamOutcome:
        """Stream the recording once; returns the outcome (the comparison is filled in)."""
        t = self.topics
        replaced = t.replaced
        wanted = None if self.writer is not None else t.inputs | replaced
        handlers = self._handlers()
        outcome, writer = self.outcome, self.writer
        for batch in _read_ahead(iter_wanted(self.log, wanted)):
            for message in batch:
                if writer is not None and message.topic not in replaced:
                    self._copy(message)
                handler = handlers.get(message.topic)
                if handler is None:
                    continue
                handler(message)
                if outcome.beyond_until and self._finished_early():
                    break
            else:
                continue
            break
        if self._pending and not outcome.stalled:
            outcome.stalled = self._why_stalled(self._pending[0].trace)
        self.comparison.finish(outcome.steps)
        return outcome

    def _handlers(self) -> dict[str, Callable[[RecordedMessage], None]]:
        """What to do with a message of each of the swapped component's topics."""
        handlers: dict[str, Callable[[RecordedMessage], None]] = {}
        handlers.update((topic, self._on_output) for topic in self.topics.outputs)
        handlers.update((topic, self._on_input) for topic in self.topics.inputs)
        handlers[self._trace_topic] = self._on_trace  # a trace topic listed as an input too
        return handlers

    def _on_input(self, m: RecordedMessage) -> None:
        outcome = self.outcome
        if not outcome.stalled and not outcome.beyond_until:
            self._inputs[(m.topic, m.sequence)] = m
            self._latest[m.topic] = m.sequence
        if self._pending:
            self._advance()

    def _on_output(self, m: RecordedMessage) -> None:
        """A recorded output (or trace): compared when its replayed counterpart is there.
        Outputs never let a step run (only inputs and traces do): no `_advance` here."""
        if self.until_ns is None or m.publish_time_ns <= self.until_ns:
            self.comparison.add_recorded(m.topic, m.sequence, m.payload, m.publish_time_ns)
        # later ones: not replayed, not kept

    def _on_trace(self, m: RecordedMessage) -> None:
        self._add_trace(m)
        self._on_output(m)
        self._advance()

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
        refs = [(r.key, r.seq) for r in trace.consumed]
        inputs = self.topics.inputs
        for key, _ in refs:
            if key not in inputs:
                raise ReplayError(
                    f"{m.topic} seq {expected}: step consumed {key!r}, which the current "
                    f"{self.topics.name} does not declare as an input "
                    f"(inputs: {sorted(inputs)})"
                )
        self.comparison.expect(expected, [(r.key, r.seq) for r in trace.produced])
        self._pending.append(_Step(trace, m.log_time_ns, refs))
        self.outcome.traces += 1

    def _advance(self) -> None:
        """Run the pending steps whose inputs have all been read, in trace order."""
        pending, inputs = self._pending, self._inputs
        while pending:
            step = pending[0]
            refs = step.refs
            for ref in refs:
                if ref not in inputs:
                    if self._lost(refs):
                        self.outcome.stalled = self._why_stalled(step.trace)
                        inputs.clear()  # stop buffering: no later step can run
                        pending.clear()
                    return
            pending.popleft()
            inbox = [inputs.pop(ref) for ref in refs]
            index = self.outcome.steps
            outputs = self.executor.run_step(index, step.trace, inbox)
            self.outcome.steps = index + 1
            self.comparison.add_new_outputs(index, outputs)
            if self.writer is not None:
                self._write(step, outputs)

    def _write(self, step: _Step, outputs: list[NewOutput]) -> None:
        assert self.writer is not None
        for out in outputs:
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
