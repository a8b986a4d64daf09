"""One step of a component, the same for live runs and replay: call `step`, stamp the outputs
with the runtime's sequence numbers and source, and build the step trace."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from typing import Any, NamedTuple

import msgspec

from bus_schemas import Header, Message, MsgRef, StepTrace
from components.runtime.contract import Component, ComponentError

STEP_TRACE_TOPIC_NOUN = "step_trace"


class StepResult(NamedTuple):
    """What one step produced: the new state, the stamped outputs and the trace."""

    state: Any
    published: list[tuple[str, Message]]
    trace: StepTrace


class Stepper:
    """Runs steps of one component and numbers its outputs per topic."""

    def __init__(self, component: Component[Any]) -> None:
        self.component = component
        self.name = component.spec.name
        self._seq: defaultdict[str, int] = defaultdict(int)
        self.trace_topic = f"{self.name}/{STEP_TRACE_TOPIC_NOUN}"
        self.steps = 0
        # output type -> its declared topic, learnt on first use (the spec's lookup walks
        # every output topic with isinstance: a few µs per step of a replay)
        self._topic_of: dict[type[Any], str] = {}

    def next_seq(self, topic: str) -> int:
        seq = self._seq[topic]
        self._seq[topic] = seq + 1
        return seq

    def stamp_output(self, topic: str, message: Message) -> Message:
        """Give an output its final header: the component's stamp, our seq and source."""
        header = Header(
            stamp_ns=message.header.stamp_ns, seq=self.next_seq(topic), source=self.name
        )
        return msgspec.structs.replace(message, header=header)

    def topic_of(self, message: Message) -> str:
        """The declared output topic of a step's output. Raises ComponentError if the output
        is not a message or not declared."""
        kind: type[Any] = type(message)
        topic = self._topic_of.get(kind)
        if topic is None:
            if not hasattr(message, "header"):
                raise ComponentError(f"{self.name}: step returned a non-message {message!r}")
            topic = self._topic_of[kind] = self.component.spec.output_topic_of(message)
        return topic

    def run(self, state: Any, inbox: Sequence[tuple[str, Message]], now_ns: int) -> StepResult:
        """Run one step on an inbox of (topic, message) in canonical order."""
        new_state, outputs = self.component.step(state, [m for _, m in inbox], now_ns)
        # `stamp_output` inlined: this runs for every output of every step of a replay
        name, seqs, topics, replace = self.name, self._seq, self._topic_of, msgspec.structs.replace
        published: list[tuple[str, Message]] = []
        for message in outputs:
            topic = topics.get(type(message)) or self.topic_of(message)
            seq = seqs[topic]
            seqs[topic] = seq + 1
            header = Header(stamp_ns=message.header.stamp_ns, seq=seq, source=name)
            published.append((topic, replace(message, header=header)))
        trace = StepTrace(
            header=Header(stamp_ns=now_ns, seq=self.next_seq(self.trace_topic), source=name),
            now_ns=now_ns,
            consumed=tuple([MsgRef(key=t, seq=m.header.seq) for t, m in inbox]),
            produced=tuple([MsgRef(key=t, seq=m.header.seq) for t, m in published]),
        )
        self.steps += 1
        return StepResult(new_state, published, trace)
