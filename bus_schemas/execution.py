"""What the FSM publishes: the active part of the plan and its own state."""

from __future__ import annotations

from bus_schemas.header import Header
from bus_schemas.record import Record


class SegmentActivation(Record, frozen=True, tag="execution.SegmentActivation/1"):
    """Which part of the plan the controller runs at this tick, published every tick.

    Attributes:
        part_index: Index into `Plan.parts`; -1 when no part is active (hold still).
        kind: The part's edge kind (what the controller synthesis reads).
        t_plan_s: Time along the plan at which the reference is evaluated.
        open_loop: Omit the measured (vision) task.
        stop: Zero command (robot stopped: run done, failed or aborted).
        plan_rate: d(t_plan)/dt: 1 following the plan, 0 holding (waiting for the measured
            error to converge), -1 retreating along the part; scales the feed-forward.
    """

    header: Header
    part_index: int
    kind: str = ""
    t_plan_s: float = 0.0
    open_loop: bool = False
    stop: bool = False
    plan_rate: float = 1.0


class FsmState(Record, frozen=True, tag="execution.FsmState/1"):
    """The FSM's state; published every tick, and `transition` is set on the tick it changed.

    Attributes:
        state: ``init``, ``part:<i>``, ``done``, ``failed`` or ``aborted``.
        part_index: Current part, -1 outside parts.
        transition: ``"<from> -> <to>"`` on the tick of a transition, else empty.
        reason: Why the last transition happened.
        retries: Retries used on the current part.
    """

    header: Header
    state: str
    part_index: int = -1
    transition: str = ""
    reason: str = ""
    retries: int = 0
