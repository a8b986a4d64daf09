"""The controller component: joint state + FSM activation + plan + vision → velocity command.

Per control tick k (DESIGN §4.3, §7): q from the joint state of k (encoders + odometry), the
reference (q_ref, v_ref) of the plan at the activation's `t_plan_s` (v_ref scaled by its
`plan_rate`), the part's controller from the synthesis table by the activation's kind, and, on
parts with the gripper-in-handle task, the relative pose of the tool tip w.r.t. the part's hole
MEASURED in the newest image that shows both the tool and the part (`measurement`), stamped with
that image's time and propagated to now by the library's delay compensation. Outputs, every
tick: `controller/command` (always within the velocity limits; zero on `stop`, with no active
part, on invalid input), `controller/task_errors`, and `controller/event` when something
notable happens (measurement lost / recovered, invalid input, plan rejected).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import NamedTuple, TypeVar

import numpy as np
import numpy.typing as npt

from bus_schemas import (
    Event,
    JointCommand,
    JointState,
    Message,
    ObjectPoses,
    Plan,
    SegmentActivation,
    TaskError,
    TaskErrors,
)
from components.controller.command import ControllerConfig, Measurement
from components.controller.command import TaskError as LibraryTaskError
from components.controller.component_config import (
    ControllerComponentConfig,
    ControllerComponentState,
)
from components.controller.control_space import ControlSpace
from components.controller.delay import push_configuration
from components.controller.errors import ControllerError
from components.controller.joint_io import JointLayout
from components.controller.limits import build_limit_tables, compute_command_bounds
from components.controller.measurement import (
    SeenObjects,
    absorb_object_poses,
    compute_tip_in_hole,
)
from components.controller.part_controllers import PartControllers, uses_measured_task
from components.controller.plan_input import PlanRejected, checked_trajectory
from components.controller.synthesis import GRIPPER_IN_HANDLE
from components.controller.tasks import Reference
from components.robot_model import build_robot_model
from components.runtime.contract import ComponentSpec, InputSpec, stamp
from components.scenario.for_component import scenario_for

FloatArray = npt.NDArray[np.float64]
State = ControllerComponentState
M = TypeVar("M")


class _PartResult(NamedTuple):
    """What running the active part gave: the command (None: zero) and the task errors."""

    u: FloatArray | None
    errors: tuple[LibraryTaskError, ...] = ()
    problem: str = ""


def _last(inbox: Sequence[Message], kind: type[M]) -> M | None:
    return next((m for m in reversed(inbox) if isinstance(m, kind)), None)


class ControllerComponent:
    """Hierarchical task controller of the current plan part, one step per control tick."""

    Config = ControllerComponentConfig

    def __init__(self, config: ControllerComponentConfig) -> None:
        """Build the robot model, limits and part controllers once (read-only afterwards).

        Raises:
            ComponentError: If the scenario cannot be loaded.
        """
        self.config = config
        scenario = scenario_for("controller", config.scenario)
        self.scenario = scenario
        self.robot = build_robot_model(scenario.robot_spec())
        period = scenario.timing.control_period_ns
        self.library_config = ControllerConfig(
            hqp=config.hqp,
            limits=config.limits,
            drive="differential",  # JointCommand carries (v, ω) only
            history_ns=config.max_measurement_age_ns + 2 * period,
            max_measurement_age_ns=config.max_measurement_age_ns,
        )
        self.parts = PartControllers(self.robot, scenario, config.gains, self.library_config)
        space = ControlSpace.from_robot(self.robot, "differential")
        self.layout = JointLayout(self.robot, space)
        self._tables = build_limit_tables(self.robot, space, config.limits)
        self._T_tool_tip = scenario.tool.bit.T_tool_tip()
        # the last (image, handle) → tip-in-hole pose: an image serves ~20 ticks (see _tip_in_hole)
        self._last_tip_in_hole: tuple[SeenObjects, str, FloatArray] | None = None
        self.spec = ComponentSpec(
            name="controller",
            inputs={
                "sim/joint_state": InputSpec("barrier", period, 0),
                "fsm/activation": InputSpec("barrier", period, 0),
                "vision/object_poses": InputSpec(
                    "barrier", scenario.camera.period_ns, config.vision_latency_ns
                ),
                # asked for by the FSM at tick 0, needed from tick 1 (as the FSM does)
                "planner/plan": InputSpec("latched", 0, period),
            },
            outputs={
                "controller/command": (JointCommand,),
                "controller/task_errors": (TaskErrors,),
                "controller/event": (Event,),
            },
            period_ns=period,
        )

    def initial_state(self, seed: int) -> ControllerComponentState:
        del seed  # the controller draws no random numbers
        return ControllerComponentState()

    def step(
        self, state: State, inbox: Sequence[Message], now_ns: int
    ) -> tuple[State, list[Message]]:
        """One control tick: always one command and one TaskErrors, plus events."""
        state, events = self._absorb(state, inbox, now_ns)
        joint_state = _last(inbox, JointState)
        activation = _last(inbox, SegmentActivation)
        if joint_state is not None:
            state = replace(state, joint_names=joint_state.names)
        q, problem = None, "no joint state"
        if joint_state is not None:
            q, problem = self.layout.configuration_of(joint_state)
        result = _PartResult(None, problem=problem)
        if q is not None:
            history = push_configuration(
                state.control.history, now_ns, q, self.library_config.history_ns
            )
            state = replace(state, control=replace(state.control, history=history))
            result = _PartResult(None)
            if activation is not None and not activation.stop and activation.part_index >= 0:
                state, result, part_events = self._run_part(state, activation, q, now_ns)
                events += part_events
        state, problem_events = self._report_problem(state, result.problem, now_ns)
        names = state.joint_names or self.layout.joint_names
        u = self._bounded(result.u, q)
        part_index = activation.part_index if activation is not None else -1
        return state, [
            self.layout.command_message(names, u, now_ns),
            _task_errors(now_ns, part_index, result.errors),
            *events,
            *problem_events,
        ]

    def _absorb(
        self, state: State, inbox: Sequence[Message], now_ns: int
    ) -> tuple[State, list[Message]]:
        """Take new plans and vision results into the state."""
        events: list[Message] = []
        tool, part = self.scenario.tool.name, self.scenario.part.name
        for message in inbox:
            if isinstance(message, ObjectPoses):
                state = replace(state, seen=absorb_object_poses(state.seen, message, tool, part))
            elif isinstance(message, Plan):
                try:
                    trajectory = checked_trajectory(message, self.robot)
                except PlanRejected as exc:
                    events.append(
                        Event(header=stamp(now_ns), kind="plan_rejected", message=str(exc))
                    )
                    continue
                generation = state.plan_generation + 1
                state = replace(
                    state, plan=message, trajectory=trajectory, plan_generation=generation
                )
        return state, events

    def _run_part(
        self, state: State, activation: SegmentActivation, q: FloatArray, now_ns: int
    ) -> tuple[State, _PartResult, list[Message]]:
        """Run the active part's controller (see the module docstring)."""
        plan, trajectory = state.plan, state.trajectory
        if plan is None or trajectory is None:
            return state, _PartResult(None, problem="a part is active but no plan arrived"), []
        if activation.part_index >= len(plan.parts):
            why = f"part {activation.part_index} is not in the plan ({len(plan.parts)} parts)"
            return state, _PartResult(None, problem=why), []
        if not (np.isfinite(activation.t_plan_s) and np.isfinite(activation.plan_rate)):
            return state, _PartResult(None, problem="activation time or rate not finite"), []
        part = plan.parts[activation.part_index]
        kind = activation.kind or part.kind
        measured = not (self.config.open_loop or activation.open_loop) and uses_measured_task(kind)
        state, measurement, events = self._measurement(state, part.handle, measured, now_ns)
        lost = measured and measurement is None
        try:
            controller = self.parts.get(kind, part.handle, open_loop=not measured or lost)
        except ControllerError as exc:
            return state, _PartResult(None, problem=f"part {activation.part_index}: {exc}"), events
        key = (state.plan_generation, activation.part_index)
        control = state.control
        if key != state.active:  # a held measurement belongs to its part's hole
            control = replace(control, measurements=())
        point = trajectory.evaluate(self.robot.model, activation.t_plan_s)
        reference = Reference(point.q, point.v * activation.plan_rate)
        control, command = controller.compute_command(
            control, q, reference, () if measurement is None else (measurement,), now_ns
        )
        state = replace(state, control=control, active=key)
        u: FloatArray | None = command.u
        if command.status == "invalid_input":
            return state, _PartResult(None, command.errors, "non-finite plan reference"), events
        if lost:
            u = None if self.config.on_measurement_loss == "stop" else u * self.config.slow_scale
        return state, _PartResult(u, command.errors), events

    def _measurement(
        self, state: State, handle: str, measured: bool, now_ns: int
    ) -> tuple[State, Measurement | None, list[Message]]:
        """The measured tip-in-hole pose if fresh; lost / recovered events on a change."""
        if not measured:
            return state, None, []
        seen = state.seen
        age_ns = None if seen is None else now_ns - seen.stamp_ns
        fresh = age_ns is not None and 0 <= age_ns <= self.config.max_measurement_age_ns
        events: list[Message] = []
        if fresh == state.measurement_lost:
            kind = "measurement_recovered" if fresh else "measurement_lost"
            age = "never seen" if age_ns is None else f"last seen {age_ns * 1e-6:.0f} ms ago"
            limit = self.config.max_measurement_age_ns * 1e-6
            values = {} if age_ns is None else {"age_ms": age_ns * 1e-6}
            message = f"tool and part together in one image: {age} (max {limit:.0f} ms)"
            events.append(Event(header=stamp(now_ns), kind=kind, message=message, values=values))
            state = replace(state, measurement_lost=not fresh)
        if not fresh or seen is None:
            return state, None, events
        try:
            hole = self.parts.hole(handle)
        except ControllerError:
            return state, None, events  # reported when the part's controller is built
        T_hole_tip = self._tip_in_hole(seen, handle, hole.T_part_hole)
        return state, Measurement(GRIPPER_IN_HANDLE, T_hole_tip, seen.stamp_ns), events

    def _tip_in_hole(self, seen: SeenObjects, handle: str, T_part_hole: FloatArray) -> FloatArray:
        """`compute_tip_in_hole`, computed once per image and handle, not once per tick.

        A cache, not state: the entry keeps the `seen` it was computed from, so an identity
        check proves a hit, and a hit returns what the computation would.
        """
        last = self._last_tip_in_hole
        if last is not None and last[0] is seen and last[1] == handle:
            return last[2]
        T_hole_tip = compute_tip_in_hole(seen, self._T_tool_tip, T_part_hole)
        T_hole_tip.flags.writeable = False  # shared by the ticks of this image
        self._last_tip_in_hole = (seen, handle, T_hole_tip)
        return T_hole_tip

    def _report_problem(
        self, state: State, problem: str, now_ns: int
    ) -> tuple[State, list[Message]]:
        """An `invalid_input` event when the problem changes (not on every tick)."""
        if problem == state.problem:
            return state, []
        state = replace(state, problem=problem)
        if not problem:
            return state, []
        return state, [Event(header=stamp(now_ns), kind="invalid_input", message=problem)]

    def _bounded(self, u: FloatArray | None, q: FloatArray | None) -> FloatArray | None:
        """u clipped to the command bounds at q; None (zero) if u or q is unusable."""
        if u is None or q is None or not np.all(np.isfinite(u)):
            return None
        bounds = compute_command_bounds(self._tables, q, self.config.limits)
        return np.clip(u, bounds.lower, bounds.upper)


def _task_errors(now_ns: int, part_index: int, errors: tuple[LibraryTaskError, ...]) -> TaskErrors:
    return TaskErrors(
        header=stamp(now_ns),
        part_index=part_index,
        tasks=tuple(
            TaskError(
                name=e.name,
                level=e.level,
                error=tuple(float(x) for x in e.error),
                linear_norm=float(e.linear_norm),
                angular_norm=float(e.angular_norm),
                measured=e.source == "measured",
            )
            for e in errors
        ),
    )
