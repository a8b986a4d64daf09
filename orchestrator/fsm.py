"""The execution FSM as a pure transition table (STYLE §5.13), unit-tested without processes.

Modes: init (no plan yet), one mode per phase of the current part, done, failed, aborted. On
approach parts the FSM first holds the reference at the pre-grasp (``align``) until the
measured error is below the threshold, then follows the part (``advance``), then holds at its
end (``settle``) until the error is small again. A timeout while aligning or settling makes it
``retreat`` along the part and retry once; a second timeout fails the run. A support task
(a humanoid's sole) whose height error grows past a bound fails the run at once, in any mode:
the robot is coming off its feet, and going on (or retreating) would make it fall.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Final, NamedTuple


class Mode(enum.Enum):
    INIT = "init"
    ADVANCE = "advance"
    ALIGN = "align"
    SETTLE = "settle"
    RETREAT = "retreat"
    DONE = "done"
    FAILED = "failed"
    ABORTED = "aborted"


class Event(enum.Enum):
    PLAN = "plan received"
    PLAN_FAILED = "planner failed"
    PART_END = "part end time reached"
    CONVERGED = "measured error below threshold"
    TIMEOUT = "measured error did not converge in time"
    BACK_AT_START = "retreated to the start of the part"
    RUN_TIMEOUT = "run took longer than allowed"
    SUPPORT_LOST = "a sole is leaving the floor"
    ABORT = "aborted"


class Target(enum.Enum):
    """Where a transition leads; `NEXT_PART` and `RETRY` are resolved with the plan."""

    START = "first part"
    NEXT_PART = "next part, or done after the last"
    END_OF_PART = "settle on a servoed part, else next part"
    ADVANCE = "follow the part"
    RETRY = "retreat and retry, or fail when retries are used up"
    ALIGN = "hold at the start of the part"
    FAILED = "failed"
    ABORTED = "aborted"


FINAL: Final = frozenset({Mode.DONE, Mode.FAILED, Mode.ABORTED})

TRANSITIONS: Final[Mapping[tuple[Mode, Event], Target]] = {
    (Mode.INIT, Event.PLAN): Target.START,
    (Mode.INIT, Event.PLAN_FAILED): Target.FAILED,
    (Mode.ADVANCE, Event.PART_END): Target.END_OF_PART,
    (Mode.ALIGN, Event.CONVERGED): Target.ADVANCE,
    (Mode.ALIGN, Event.TIMEOUT): Target.RETRY,
    (Mode.SETTLE, Event.CONVERGED): Target.NEXT_PART,
    (Mode.SETTLE, Event.TIMEOUT): Target.RETRY,
    (Mode.RETREAT, Event.BACK_AT_START): Target.ALIGN,
}


def next_target(mode: Mode, event: Event) -> Target | None:
    """Where an event leads from a mode; None: no transition."""
    if mode in FINAL:
        return None
    if event is Event.ABORT:
        return Target.ABORTED
    if event in (Event.RUN_TIMEOUT, Event.SUPPORT_LOST):
        return Target.FAILED
    return TRANSITIONS.get((mode, event))


@dataclass(frozen=True)
class PartInfo:
    """What the FSM needs of a plan part."""

    t_start_ns: int
    t_end_ns: int
    kind: str

    @staticmethod
    def from_seconds(t_start_s: float, t_end_s: float, kind: str) -> PartInfo:
        # Integer nanoseconds: plan time advances by whole ticks, with no float drift.
        return PartInfo(round(t_start_s * 1e9), round(t_end_s * 1e9), kind)


@dataclass(frozen=True)
class FsmConfig:
    """Attributes:
    period_ns: Tick (the control period).
    servo_kinds: Part kinds that wait for the measured error: approach parts (tool to hole,
        gripper to handle) and place parts (object on its surface; the gripper opens after).
    linear_threshold_m / angular_threshold_rad: Converged when both norms are below.
    converge_timeout_s: Hold at most this long before retreating (or failing).
    max_retries: Retreat-and-retry attempts per part.
    max_run_s: Simulation-time bound of the whole run.
    open_loop: No measured task: approach parts are followed like any other part.
    support_tasks: Names of the tasks that hold the robot on the floor (a humanoid's soles;
        none for a wheeled base).
    max_support_lift_m: A support task's height error (the z of its linear error) beyond this
        fails the run: the sole is leaving the floor. (Measured over the box flip's seeds 0-9:
        at most 1.3 mm in a successful run; seed 3, leaning on the table through its forearm,
        lifts a foot at 4 mm/s and falls when it retreats. Those runs rocked on their feet;
        steadied, the seeds measured since (0, 2, 8) stay within 1.1 mm.)
    """

    period_ns: int = 5_000_000
    servo_kinds: tuple[str, ...] = ("approach", "place")
    linear_threshold_m: float = 0.001
    angular_threshold_rad: float = 0.02
    converge_timeout_s: float = 8.0
    max_retries: int = 1
    max_run_s: float = 600.0
    open_loop: bool = False
    support_tasks: tuple[str, ...] = ()
    max_support_lift_m: float = 0.005


@dataclass(frozen=True)
class FsmState:
    """The FSM's whole state (encodable, so replay can snapshot it)."""

    mode: Mode = Mode.INIT
    part: int = -1
    t_plan_ns: int = 0
    hold_ns: int = 0
    retries: int = 0
    reason: str = ""
    transition: str = ""


def label(state: FsmState) -> str:
    """Human-readable state name, e.g. ``part:3/align``."""
    if state.part < 0 or state.mode in FINAL or state.mode is Mode.INIT:
        return state.mode.value
    return f"part:{state.part}/{state.mode.value}"


def _enter_part(
    state: FsmState, parts: tuple[PartInfo, ...], index: int, cfg: FsmConfig
) -> FsmState:
    if index >= len(parts):
        return replace(state, mode=Mode.DONE, t_plan_ns=parts[-1].t_end_ns, hold_ns=0)
    part = parts[index]
    mode = Mode.ALIGN if _servoed(part, cfg) else Mode.ADVANCE
    return replace(state, mode=mode, part=index, t_plan_ns=part.t_start_ns, hold_ns=0, retries=0)


def _servoed(part: PartInfo, cfg: FsmConfig) -> bool:
    return part.kind in cfg.servo_kinds and not cfg.open_loop


def _resolve(
    state: FsmState, target: Target, parts: tuple[PartInfo, ...], cfg: FsmConfig
) -> FsmState:
    if target is Target.START:
        return _enter_part(state, parts, 0, cfg)
    if target is Target.END_OF_PART:
        if _servoed(parts[state.part], cfg):
            return replace(state, mode=Mode.SETTLE, hold_ns=0)
        return _enter_part(state, parts, state.part + 1, cfg)
    if target is Target.NEXT_PART:
        return _enter_part(state, parts, state.part + 1, cfg)
    if target is Target.RETRY:
        if state.retries >= cfg.max_retries:
            return replace(state, mode=Mode.FAILED)
        return replace(state, mode=Mode.RETREAT, hold_ns=0, retries=state.retries + 1)
    mode = {Target.ADVANCE: Mode.ADVANCE, Target.ALIGN: Mode.ALIGN,
            Target.FAILED: Mode.FAILED, Target.ABORTED: Mode.ABORTED}[target]  # fmt: skip
    return replace(state, mode=mode, hold_ns=0)


def apply_event(
    state: FsmState, event: Event, parts: tuple[PartInfo, ...], cfg: FsmConfig
) -> FsmState:
    """Apply one event through the table; records the transition and its reason."""
    target = next_target(state.mode, event)
    if target is None:
        return replace(state, transition="")
    new = _resolve(state, target, parts, cfg)
    where = f" on part {state.part}" if state.part >= 0 else ""
    return replace(
        new, reason=f"{event.value}{where}", transition=f"{label(state)} -> {label(new)}"
    )


class ErrorNorms(NamedTuple):
    """The measured task's error of the previous tick (None: no measured task)."""

    linear_m: float
    angular_rad: float


def detect_event(
    state: FsmState, parts: tuple[PartInfo, ...], error: ErrorNorms | None, cfg: FsmConfig
) -> tuple[FsmState, Event | None]:
    """Advance the clocks of the current mode by one tick and say what happened."""
    dt = cfg.period_ns
    if state.mode is Mode.ADVANCE:
        part = parts[state.part]
        t = min(state.t_plan_ns + dt, part.t_end_ns)
        return replace(state, t_plan_ns=t), Event.PART_END if t >= part.t_end_ns else None
    if state.mode is Mode.RETREAT:
        part = parts[state.part]
        t = max(state.t_plan_ns - dt, part.t_start_ns)
        return replace(state, t_plan_ns=t), Event.BACK_AT_START if t <= part.t_start_ns else None
    if state.mode in (Mode.ALIGN, Mode.SETTLE):
        held = replace(state, hold_ns=state.hold_ns + dt)
        if (
            error is not None
            and error.linear_m <= cfg.linear_threshold_m
            and (error.angular_rad <= cfg.angular_threshold_rad)
        ):
            return held, Event.CONVERGED
        return held, Event.TIMEOUT if held.hold_ns >= cfg.converge_timeout_s * 1e9 else None
    return state, None


def plan_rate(mode: Mode) -> float:
    """d(t_plan)/dt in a mode: the feed-forward scale the controller applies."""
    return {Mode.ADVANCE: 1.0, Mode.RETREAT: -1.0}.get(mode, 0.0)
