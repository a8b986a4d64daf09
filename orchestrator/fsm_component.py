"""The FSM as a component (process "fsm"): asks for the plan, then runs its parts in turn.

Tick 0 publishes the plan request; the plan is a latched input needed from tick 1 on, so the
whole system waits for it (in wall time) without any dependence on when it arrives. Every tick
publishes the activation the controller runs (computed from the controller's task errors of
the previous tick: lag one tick) and the FSM's state.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from bus_schemas import (
    FsmState as FsmStateMsg,
)
from bus_schemas import (
    Message,
    Plan,
    PlanFailed,
    PlanRequest,
    SegmentActivation,
    TaskErrors,
)
from components.controller.synthesis import HumanoidFrames
from components.runtime.contract import ComponentSpec, InputSpec, stamp
from components.scenario.for_component import scenario_for
from components.scenario.task import BoxFlipTask
from orchestrator.fsm import (
    FINAL,
    ErrorNorms,
    Event,
    FsmConfig,
    FsmState,
    Mode,
    PartInfo,
    apply_event,
    detect_event,
    label,
    plan_rate,
)


@dataclass(frozen=True)
class FsmComponentConfig:
    """Attributes:
    scenario: Scenario file; its text goes in the plan request, its control rate is our tick.
    plan_seed: Planner seed.
    goal: Hole names to visit (empty: the whole task); a box flip: ["placed"] ends after the
        retreat from the placed box (no way back home).
    fsm: Thresholds, timeouts and the open-loop switch (its period is the scenario's).
    """

    scenario: str
    plan_seed: int = 0
    goal: tuple[str, ...] = ()
    fsm: FsmConfig = field(default_factory=FsmConfig)


@dataclass(frozen=True)
class FsmComponentState:
    fsm: FsmState = field(default_factory=FsmState)
    parts: tuple[PartInfo, ...] = ()
    plan_failure: str = ""


GRASP_CONVERGENCE = 1.0 / 3.0  # box flip: converged within this fraction of the clearance
# The controller's sole tasks: a box flip's support
HUMANOID_SUPPORT_TASKS = tuple(name for name, _ in HumanoidFrames().sole_tasks)


class FsmComponent:
    """Runs the plan's parts: activation of each part, waiting for servo convergence."""

    Config = FsmComponentConfig

    def __init__(self, config: FsmComponentConfig) -> None:
        scenario = scenario_for("fsm", config.scenario, tasks=("deburring", "box_flip"))
        self.scenario_text = Path(config.scenario).read_text()
        self.config = config
        period = scenario.timing.control_period_ns
        self.fsm_config = replace(config.fsm, period_ns=period)
        if isinstance(scenario.task, BoxFlipTask):
            # A grasp holds within the handle's clearance (1 cm), not the hole's 2 mm: converge
            # to a third of the tightest clearance rather than the bit's 1 mm.
            clearance = min(h.clearance_m for h in scenario.task.box.handles)
            threshold = max(self.fsm_config.linear_threshold_m, clearance * GRASP_CONVERGENCE)
            self.fsm_config = replace(
                self.fsm_config,
                linear_threshold_m=threshold,
                support_tasks=self.fsm_config.support_tasks or HUMANOID_SUPPORT_TASKS,
            )
        self.spec = ComponentSpec(
            name="fsm",
            inputs={
                "planner/plan": InputSpec("latched", 0, period),
                "controller/task_errors": InputSpec("barrier", period, period),
            },
            outputs={
                "fsm/plan_request": (PlanRequest,),
                "fsm/activation": (SegmentActivation,),
                "fsm/state": (FsmStateMsg,),
            },
            period_ns=period,
        )

    def initial_state(self, seed: int) -> FsmComponentState:
        del seed  # the FSM draws no random numbers
        return FsmComponentState()

    def step(
        self, state: FsmComponentState, inbox: Sequence[Message], now_ns: int
    ) -> tuple[FsmComponentState, list[Message]]:
        outputs: list[Message] = []
        if now_ns == 0:
            request = PlanRequest(
                header=stamp(now_ns), request_id=1, seed=self.config.plan_seed,
                scenario_toml=self.scenario_text, goal=self.config.goal,
            )  # fmt: skip
            outputs.append(request)
        state, event = self._event(state, inbox, now_ns)
        fsm = (
            state.fsm
            if event is None
            else apply_event(state.fsm, event, state.parts, self.fsm_config)
        )
        if event is None:
            fsm = replace(fsm, transition="")
        state = replace(state, fsm=fsm)
        return state, [*outputs, *self._publish(state, now_ns)]

    def _event(
        self, state: FsmComponentState, inbox: Sequence[Message], now_ns: int
    ) -> tuple[FsmComponentState, Event | None]:
        if state.fsm.mode is Mode.INIT:
            for message in inbox:
                if isinstance(message, Plan):
                    parts = tuple(
                        PartInfo.from_seconds(p.t_start_s, p.t_end_s, p.kind) for p in message.parts
                    )
                    return replace(state, parts=parts), Event.PLAN
                if isinstance(message, PlanFailed):
                    why = f"{message.reason}: {message.subject}"
                    return replace(state, plan_failure=why), Event.PLAN_FAILED
            return state, None
        if state.fsm.mode in FINAL:
            return state, None
        if now_ns * 1e-9 > self.fsm_config.max_run_s:
            return state, Event.RUN_TIMEOUT
        if _support_lift(inbox, self.fsm_config.support_tasks) > self.fsm_config.max_support_lift_m:
            return state, Event.SUPPORT_LOST
        fsm, event = detect_event(state.fsm, state.parts, _measured_error(inbox), self.fsm_config)
        return replace(state, fsm=fsm), event

    def _publish(self, state: FsmComponentState, now_ns: int) -> list[Message]:
        fsm = state.fsm
        part = state.parts[fsm.part] if 0 <= fsm.part < len(state.parts) else None
        active = part is not None and fsm.mode not in FINAL
        reason = fsm.reason if not state.plan_failure else f"{fsm.reason} ({state.plan_failure})"
        return [
            SegmentActivation(header=stamp(now_ns), part_index=fsm.part if active else -1,
                              kind=part.kind if active and part else "",
                              t_plan_s=fsm.t_plan_ns * 1e-9,
                              open_loop=self.fsm_config.open_loop, stop=fsm.mode in FINAL,
                              plan_rate=plan_rate(fsm.mode)),
            FsmStateMsg(header=stamp(now_ns), state=label(fsm), part_index=fsm.part,
                        transition=fsm.transition, reason=reason, retries=fsm.retries),
        ]  # fmt: skip


def _latest_errors(inbox: Sequence[Message]) -> TaskErrors | None:
    errors = [m for m in inbox if isinstance(m, TaskErrors)]
    return errors[-1] if errors else None


def _support_lift(inbox: Sequence[Message], support_tasks: tuple[str, ...]) -> float:
    """The largest height error (z of the linear error) of the support tasks in the latest
    TaskErrors (0: none)."""
    latest = _latest_errors(inbox)
    if latest is None or not support_tasks:
        return 0.0
    lifts = [abs(t.error[2]) for t in latest.tasks if t.name in support_tasks and len(t.error) > 2]
    return max(lifts, default=0.0)


def _measured_error(inbox: Sequence[Message]) -> ErrorNorms | None:
    """The worst measured task error of the latest TaskErrors, or None without one."""
    latest = _latest_errors(inbox)
    if latest is None:
        return None
    measured = [t for t in latest.tasks if t.measured]
    if not measured:
        return None
    return ErrorNorms(max(t.linear_norm for t in measured), max(t.angular_norm for t in measured))
