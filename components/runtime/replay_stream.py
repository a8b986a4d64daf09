"""One streaming pass over a recording: rebuild each step's inbox from the step traces, run it
(in-process or on a live process), compare the outputs and write the new file.

Only the swapped component's input topics are buffered, each message until the step that
consumed it has run; recorded outputs wait for their replayed counterpart. Nothing else is
kept (images of topics the component does not read are skipped, or copied through when a new
file is written).

The pass costs a few tens of µs per step of Python on top of the component's own step (the
issue's goal is 20 % of a controller tick), so the per-message path is kept short: messages
come as plain tuples, one handler per topic looked up in a dict, the inbox references of a
step computed once from its trace, and recorded payloads compared as bytes (decoded only if
they differ). Messages come a chunk at a time: the steps a chunk completes run once it is
taken in, then their outputs are compared, so each phase's code and data stay in the CPU
caches that a component's step evicts. When a new file is written, each message's steps run
before the next message is read, so the new file keeps the recording's order.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Final, NamedTuple, Protocol

import msgspec

from bus_schemas import Message, SchemaError, StepTrace, decode
from components.recorder.reader import McapLog, RecordedMessage
from components.runtime.replay_compare import Comparison, NewOutput
from components.runtime.replay_config import ReplayError
from components.runtime.replay_read import Record, as_record, wanted_runs
from components.runtime.replay_writer import ReplayWriter

__all__ = ["NewOutput", "ReadyStep", "ReplayStream", "StepExecutor", "StreamOutcome", "Topics"]

# The codec's decoder without `decode`'s wrapper; a payload it refuses, or that is not a step
# trace, goes through `decode` again for the error naming the field.
_DECODER: Final[msgspec.msgpack.Decoder[Message]] = msgspec.msgpack.Decoder(Message)
_DECODE_ERRORS: Final = (msgspec.ValidationError, msgspec.DecodeError, UnicodeDecodeError)


class ReadyStep(NamedTuple):
    """A recorded step whose inputs have all been read: its number (from 0), its trace, the
    trace's log time (the new file's log time of its outputs) and its inbox in recorded order."""

    number: int
    trace: StepTrace
    log_time_ns: int
    inbox: list[Record]


class StepExecutor(Protocol):
    """Runs the swapped component's steps: in this process, or as a live process."""

    def run_steps(self, steps: Sequence[ReadyStep]) -> Iterator[list[NewOutput]]:
        """Run the steps in order, yielding each one's outputs (its trace last) once it ran."""
        ...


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
        self._inputs: dict[tuple[str, int], Record] = {}
        self._pending: deque[_Step] = deque()
        self._ready: list[ReadyStep] = []
        self._scheduled = 0  # steps made ready so far (run or about to be)
        self._latest: dict[str, int] = {}
        self._trace_topic = topics.trace
        self._handlers = self._handlers_by_topic()
        self.outcome = StreamOutcome()

    def run(self) -> StreamOutcome:
        """Stream the recording once; returns the outcome (the comparison is filled in)."""
        for run in self._runs():
            if self._take(run):
                break
        outcome = self.outcome
        if self._pending and not outcome.stalled:
            outcome.stalled = self._why_stalled(self._pending[0].trace)
        self.comparison.finish(outcome.steps)
        return outcome

    def _runs(self) -> Iterator[list[Record]]:
        """The messages to go through, in runs; one message a run when writing a new file."""
        t = self.topics
        if self.writer is None:
            return wanted_runs(self.log, t.inputs | t.replaced)
        return self._copying(self.log.iter_messages(None))

    def _copying(self, messages: Iterator[RecordedMessage]) -> Iterator[list[Record]]:
        replaced, writer = self.topics.replaced, self.writer
        assert writer is not None
        for m in messages:
            if m.topic not in replaced:
                writer.copy(m)
            yield [as_record(m)]

    def _take(self, run: list[Record]) -> bool:
        """Take in a run of messages, then run the steps it made ready. True: the rest of the
        recording is not needed."""
        handlers, outcome = self._handlers, self.outcome
        try:
            for record in run:
                handler = handlers.get(record[0])
                if handler is None:
                    continue
                handler(record)
                if outcome.beyond_until:
                    self._flush()
                    if self._finished_early():
                        return True
        except Exception:
            self._flush()  # steps made ready before the failing message: they ran first
            raise
        self._flush()
        return False

    def _handlers_by_topic(self) -> dict[str, Callable[[Record], None]]:
        """What to do with a message of each of the swapped component's topics."""
        handlers: dict[str, Callable[[Record], None]] = {}
        handlers.update((topic, self._on_output) for topic in self.topics.outputs)
        handlers.update((topic, self._on_input) for topic in self.topics.inputs)
        handlers[self._trace_topic] = self._on_trace  # a trace topic listed as an input too
        return handlers

    def _on_input(self, r: Record) -> None:
        outcome = self.outcome
        if not outcome.stalled and not outcome.beyond_until:
            topic, seq = r[0], r[4]
            self._inputs[(topic, seq)] = r
            self._latest[topic] = seq
        if self._pending:
            self._advance()

    def _on_output(self, r: Record) -> None:
        """A recorded output (or trace): compared when its replayed counterpart is there.
        Outputs never let a step run (only inputs and traces do): no `_advance` here."""
        if self.until_ns is None or r[3] <= self.until_ns:
            self.comparison.add_recorded(r[0], r[4], r[5], r[3])
        # later ones: not replayed, not kept

    def _on_trace(self, r: Record) -> None:
        self._add_trace(r)
        self._on_output(r)
        self._advance()

    def _finished_early(self) -> bool:
        """Past `until_ns` with every replayed step run and matched: the rest is not needed
        (unless the whole file is being rewritten)."""
        return (
            self.writer is None
            and self.outcome.beyond_until > 0
            and not self._pending
            and not self.comparison.waiting
        )

    def _add_trace(self, r: Record) -> None:
        outcome = self.outcome
        if outcome.stalled:
            outcome.traces += 1
            return
        trace = _decode_trace(r)
        until_ns = self.until_ns
        if outcome.beyond_until or (until_ns is not None and trace.now_ns > until_ns):
            outcome.beyond_until += 1  # steps run in trace order: all later ones too
            outcome.traces += 1
            return
        expected = outcome.traces
        if trace.header.seq != expected:
            raise ReplayError(
                f"{r[0]}: step trace seq {trace.header.seq} where {expected} was due: the "
                "recording lost step traces, so the component's state cannot be rebuilt"
            )
        refs = [(c.key, c.seq) for c in trace.consumed]
        inputs = self.topics.inputs
        for key, _ in refs:
            if key not in inputs:
                raise ReplayError(
                    f"{r[0]} seq {expected}: step consumed {key!r}, which the current "
                    f"{self.topics.name} does not declare as an input "
                    f"(inputs: {sorted(inputs)})"
                )
        self.comparison.expect(expected, [(p.key, p.seq) for p in trace.produced])
        self._pending.append(_Step(trace, r[2], refs))
        outcome.traces += 1

    def _advance(self) -> None:
        """Make ready the pending steps whose inputs have all been read, in trace order."""
        pending, inputs, ready = self._pending, self._inputs, self._ready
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
            ready.append(ReadyStep(self._scheduled, step.trace, step.log_time_ns, inbox))
            self._scheduled += 1

    def _flush(self) -> None:
        """Run the ready steps, then compare (and write) their outputs."""
        ready = self._ready
        if not ready:
            return
        self._ready = []
        results = self.executor.run_steps(ready)
        if self.writer is None:  # all steps, then all comparisons: each loop's code stays hot
            results = list(results)
        add_new_outputs, writer = self.comparison.add_new_outputs, self.writer
        for step, outputs in zip(ready, results, strict=True):
            self.outcome.steps = step.number + 1
            add_new_outputs(step.number, outputs)
            if writer is not None:
                writer.write_outputs(step.log_time_ns, outputs)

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
            f"step {self._scheduled} (tick {trace.now_ns} ns) consumed "
            f"{', '.join(missing)}, which the recording does not hold; the replay stops there"
        )


def _decode_trace(r: Record) -> StepTrace:
    try:
        trace = _DECODER.decode(r[5])
        if isinstance(trace, StepTrace):
            return trace
    except _DECODE_ERRORS:
        pass
    try:
        return decode(r[5], key=r[0], expected=StepTrace)
    except SchemaError as exc:
        raise ReplayError(f"cannot read a step trace of the recording: {exc}") from None
