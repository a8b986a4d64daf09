"""The component contract: declared inputs and outputs, and a pure `step`.

A component is an object built once from its config. Its state is an explicit value that
goes into `step` and comes back out; `step` never touches the bus, a clock or a global random
generator. The runtime (live or replay) owns all of that, so the same class runs live in its
own process, in-process in tests, and under replay against a recording.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Literal, NamedTuple, Protocol, TypeVar

import msgspec

from bus_schemas import Header, Message, types_of

StateT = TypeVar("StateT")

# barrier: the step for tick t waits for this input's message of tick t - lag (one message per
#          producer period); latched: from tick `lag` on, waits until one message arrived, then
#          takes new ones as they come (a plan, asked for at tick 0 and needed from tick 1);
#          async: takes whatever has arrived. Whatever the policy, a ticking component's step
#          for tick t takes only messages stamped at or before t - lag; a latched or async
#          message that arrives after its tick ran goes to a later one (not deterministic
#          live, but step traces make replay exact).
InputPolicy = Literal["barrier", "latched", "async"]


class ComponentError(Exception):
    """A component or its declaration is wrong (bad spec, undeclared output...)."""


class InputSpec(NamedTuple):
    """How a component consumes one topic.

    Attributes:
        policy: ``barrier``, ``latched`` or ``async`` (see `InputPolicy`).
        period_ns: The producer's period on this topic (barrier inputs only).
        lag_ns: The step for tick t consumes messages stamped up to t - lag.
    """

    policy: InputPolicy = "async"
    period_ns: int = 0
    lag_ns: int = 0


class ComponentSpec(NamedTuple):
    """What a component reads and writes.

    Attributes:
        name: Process name from the launch graph (the `<component>` of its topics).
        inputs: Topic -> how it is consumed.
        outputs: Topic -> message type(s) published on it. Every output type maps to one topic.
        period_ns: Tick period; 0 for an event-driven component (one step per message).
    """

    name: str
    inputs: Mapping[str, InputSpec]
    outputs: Mapping[str, tuple[type[msgspec.Struct], ...]]
    period_ns: int = 0

    def output_topic_of(self, message: Message) -> str:
        """The declared output topic of a message. Raises ComponentError if undeclared."""
        for topic, types in self.outputs.items():
            if isinstance(message, types):
                return topic
        raise ComponentError(
            f"{self.name}: output {type(message).__name__} is not declared; "
            f"declared outputs: {dict(self.outputs)}"
        )


class Component(Protocol[StateT]):
    """The contract every component class fulfils.

    Components are built as ``cls(config)`` where config is an instance of ``cls.Config``
    (a frozen dataclass or msgspec Struct, validated at construction).
    """

    # not a ClassVar: components set it by assignment (`Config = MyConfig`), which pyright
    # does not count as one
    Config: type[Any]
    spec: ComponentSpec

    def initial_state(self, seed: int) -> StateT: ...

    def step(
        self, state: StateT, inbox: Sequence[Message], now_ns: int
    ) -> tuple[StateT, Sequence[Message]]: ...


def stamp(now_ns: int) -> Header:
    """A header for an output: the runtime fills in `seq` and `source` when publishing."""
    return Header(stamp_ns=now_ns, seq=0, source="")


def validate_spec(spec: ComponentSpec) -> None:
    """Check a spec against the topics table. Raises ComponentError naming the problem."""
    for topic in [*spec.inputs, *spec.outputs]:
        try:
            types_of(topic)
        except KeyError as exc:
            raise ComponentError(f"{spec.name}: {exc.args[0]}") from None
    for topic, declared in spec.outputs.items():
        allowed = types_of(topic)
        for t in declared:
            if t not in allowed:
                raise ComponentError(f"{spec.name}: {t.__name__} may not be published on {topic!r}")
    for topic, inp in spec.inputs.items():
        if inp.policy == "barrier" and inp.period_ns <= 0:
            raise ComponentError(f"{spec.name}: barrier input {topic!r} needs a period_ns > 0")
        if inp.policy == "barrier" and spec.period_ns <= 0:
            raise ComponentError(f"{spec.name}: barrier inputs need a ticking component")
