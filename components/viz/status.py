"""Task errors as time series, the FSM's state and part, events and faults as text logs."""

from __future__ import annotations

import rerun as rr

from bus_schemas import Event, Fault, FsmState, PlanFailed, SampledFaults, TaskErrors
from components.viz.columns import ColumnBuffer

ERRORS = "errors"
FSM = "fsm"
LOG = "log"


def error_entity(task: str, level: int, part: str) -> str:
    """``errors/<task>/level_<l>/<part>`` with part ``linear_m`` or ``angular_rad``."""
    return f"{ERRORS}/{task}/level_{level}/{part}"


class TaskErrorLog:
    """Linear and angular error norms of every task, per task and level, as time series.

    A task leaves the hierarchy between parts (the servoing task outside approaches): on the
    first tick without it its series get a NaN, which the plot draws as a gap rather than a
    line across the parts where the task was not there.
    """

    def __init__(self) -> None:
        self._present: set[tuple[str, int]] = set()

    def handle(self, columns: ColumnBuffer, msg: TaskErrors) -> None:
        stamp = msg.header.stamp_ns
        present = set()
        for task in msg.tasks:
            present.add((task.name, task.level))
            columns.scalar(error_entity(task.name, task.level, "linear_m"), stamp,
                           task.linear_norm)  # fmt: skip
            columns.scalar(error_entity(task.name, task.level, "angular_rad"), stamp,
                           task.angular_norm)  # fmt: skip
        for name, level in sorted(self._present - present):
            for part in ("linear_m", "angular_rad"):
                columns.scalar(error_entity(name, level, part), stamp, float("nan"))
        self._present = present


class FsmLog:
    """Logs the FSM's state when it changes and its part index (decimated, and on change)."""

    def __init__(self, period_ns: int) -> None:
        self._period_ns = period_ns
        self._last_state: str | None = None
        self._last_part: int | None = None
        self._last_bucket = -1

    def handle(self, stream: rr.RecordingStream, columns: ColumnBuffer, msg: FsmState) -> None:
        stamp = msg.header.stamp_ns
        if msg.state != self._last_state or msg.transition:
            text = msg.transition or msg.state
            if msg.reason:
                text += f" ({msg.reason})"
            if msg.retries:
                text += f" [retry {msg.retries}]"
            stream.log(f"{FSM}/state", rr.TextLog(text, level=_fsm_level(msg.state)))
            self._last_state = msg.state
        bucket = stamp // self._period_ns
        if bucket != self._last_bucket or msg.part_index != self._last_part:
            columns.scalar(f"{FSM}/part_index", stamp, float(msg.part_index))
            self._last_bucket, self._last_part = bucket, msg.part_index


def _fsm_level(state: str) -> rr.TextLogLevel:
    if state in {"failed", "aborted"}:
        return rr.TextLogLevel.ERROR
    return rr.TextLogLevel.INFO


def log_event(stream: rr.RecordingStream, component: str, msg: Event) -> None:
    values = " ".join(f"{k}={v:.4g}" for k, v in sorted(msg.values.items()))
    text = " ".join(s for s in (msg.kind + ":", msg.message, values) if s)
    stream.log(f"{LOG}/{component}/event", rr.TextLog(text, level=rr.TextLogLevel.INFO))


def log_fault(stream: rr.RecordingStream, component: str, msg: Fault) -> None:
    where = f" on {msg.key}" if msg.key else ""
    text = f"{msg.kind}{where} ({msg.component}): {msg.message}"
    stream.log(f"{LOG}/{component}/fault", rr.TextLog(text, level=rr.TextLogLevel.ERROR))


def log_plan_failed(stream: rr.RecordingStream, msg: PlanFailed) -> None:
    subject = f" [{msg.subject}]" if msg.subject else ""
    text = f"no plan for request {msg.request_id}{subject}: {msg.reason}"
    stream.log(f"{LOG}/planner/event", rr.TextLog(text, level=rr.TextLogLevel.WARN))


def log_sampled_faults(stream: rr.RecordingStream, msg: SampledFaults) -> None:
    b = msg.base_offset
    t = msg.tool_offset.position_m
    text = (
        f"sampled faults: base offset ({b.x_m * 100:.1f}, {b.y_m * 100:.1f}) cm, "
        f"{b.yaw_rad * 57.29578:.2f} deg; tool offset ({t[0] * 1000:.1f}, {t[1] * 1000:.1f}, "
        f"{t[2] * 1000:.1f}) mm"
    )
    stream.log(f"{LOG}/sim/event", rr.TextLog(text, level=rr.TextLogLevel.INFO))
