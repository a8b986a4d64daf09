"""Messages the runtime publishes on its own: step traces, faults, events and counters."""

from __future__ import annotations

import msgspec

from bus_schemas.header import Header, MsgRef
from bus_schemas.record import Record


class StepTrace(Record, frozen=True, tag="runtime.StepTrace/1"):
    """What one step consumed and produced, so replay can rebuild its inbox exactly.

    Attributes:
        now_ns: The tick the step ran for.
        consumed: The input messages of the step, in the order the step saw them.
        produced: The output messages of the step.
    """

    header: Header
    now_ns: int
    consumed: tuple[MsgRef, ...] = ()
    produced: tuple[MsgRef, ...] = ()


class Fault(Record, frozen=True, tag="runtime.Fault/1"):
    """Something went wrong in a component: a rejected message, an internal error, a death.

    Attributes:
        component: The component reporting (or the one that died, when `kind` is ``died``).
        kind: ``rejected_message``, ``internal_error``, ``died``...
        key: The bus key concerned, if any.
        message: Human-readable detail.
    """

    header: Header
    component: str
    kind: str
    key: str = ""
    message: str = ""


class Event(Record, frozen=True, tag="runtime.Event/1"):
    """A notable occurrence worth seeing in the recording (e.g. a measured task dropped)."""

    header: Header
    kind: str
    message: str = ""
    # The bare `dict` factory (not dict[str, float]) keeps `"default": {}` in the JSON Schema;
    # pyright infers dict[Unknown, Unknown] from it.
    values: dict[str, float] = msgspec.field(default_factory=dict)  # pyright: ignore[reportUnknownVariableType]


class KeyCounters(Record, frozen=True):
    """Counters of one key, from the component's point of view."""

    key: str
    received: int = 0
    decoded: int = 0
    rejected: int = 0
    published: int = 0


class ComponentStats(Record, frozen=True, tag="runtime.ComponentStats/1"):
    """A component's counters, published when it stops."""

    header: Header
    component: str
    steps: int
    keys: tuple[KeyCounters, ...] = ()
