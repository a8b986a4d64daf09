"""The controller component: joint state + FSM activation + plan + vision → velocity command.

Per control tick k (DESIGN §4.3, §7): q from the joint state of k (encoders + odometry; for a
free-floating humanoid the root from `sim/root_estimate`), the reference (q_ref, v_ref) of the
plan at the activation's `t_plan_s` (v_ref scaled by its `plan_rate`), the part's controller
from the synthesis table by the activation's kind, and, on parts with an edge task, its
relative pose MEASURED in the newest image that shows what it needs (`edge_targets`,
`measurement`: Tiago's tool tip in a hole; Talos' gripper on a box handle, or the held box on
the table), stamped with that image's time and propagated to now by the library's delay
compensation. Outputs, every tick: `controller/command` (always within the velocity limits;
zero on `stop`, with no active part, on invalid input), `controller/task_errors`, and
`controller/event` when something notable happens (measurement lost / recovered, invalid
input, plan rejected).

The humanoid (box flip) adds: the free flyer's 6 velocities are QP variables but only the
actuated joints are commanded (the command's base velocities are zero); the system task holds
both soles where they stand and the CoM on the plan relative to them (`support`); and
`controller/gripper` closes the gripper when the FSM leaves a completed approach part (it
leaves it only once the measured error has converged) and opens it when it leaves a completed
place part.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import NamedTuple, TypeVar

import numpy as np
import numpy.typing as npt

from bus_schemas import (
    Event,
    GripperCommand,
    JointCommand,
    JointState,
    Message,
    ObjectPoses,
    Plan,
    PlanPart,
    RootEstimate,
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
from components.controller.delay import StampedConfiguration, push_configuration
from components.controller.edge_targets import BoxFlipTargets, EdgeTarget, edge_targets
from components.controller.errors import ControllerError
from components.controller.joint_io import JointLayout
from components.controller.limits import build_limit_tables, compute_command_bounds
from components.controller.measurement import SeenObjects, absorb_object_poses
from components.controller.part_controllers import PartControllers, measured_role
from components.controller.plan_input import PlanRejected, checked_trajectory
from components.controller.robot_side import RobotSide
from components.controller.support import anchored, reanchored, take_support
from components.controller.synthesis import HumanoidFrames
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
        scenario = scenario_for("controller", config.scenario, tasks=("deburring", "box_flip"))
        self.scenario = scenario
        self.targets = edge_targets(scenario)
        spec = scenario.robot_spec()
        if isinstance(self.targets, BoxFlipTargets):  # the held-box frames of the place task
            spec = replace(spec, extra_frames=(*spec.extra_frames, *self.targets.extra_frames()))
        self.robot = build_robot_model(spec)
        self.free_flyer = self.robot.spec.base == "free_flyer"
        period = scenario.timing.control_period_ns
        # the robot starts in its home posture: inside the limits' margins whatever they are
        limits = replace(config.limits, keep_inside=scenario.robot.home)
        self.library_config = ControllerConfig(
            hqp=config.hqp,
            limits=limits,
            drive="differential",  # JointCommand carries (v, ω) only
            history_ns=config.max_measurement_age_ns + 2 * period,
            max_measurement_age_ns=config.max_measurement_age_ns,
        )
        # quasi-static balance: the CoM's ground projection (xy) on the plan's, over the feet
        self.humanoid = HumanoidFrames(com_axes=(0, 1))
        self.parts = PartControllers(
            self.robot, self.targets, config.gains, self.library_config, self.humanoid
        )
        space = ControlSpace.from_robot(self.robot, "differential")
        self.layout = JointLayout(self.robot, space)
        self._tables = build_limit_tables(self.robot, space, limits)
        self._robot_side = RobotSide(self.robot, scenario.camera.frame)
        # the last (image, target key) → measured pose: an image serves ~20 ticks (`_measured`)
        self._last_measured: tuple[SeenObjects, tuple[object, ...], FloatArray] | None = None
        inputs = {
            "sim/joint_state": InputSpec("barrier", period, 0),
            "fsm/activation": InputSpec("barrier", period, 0),
            "vision/object_poses": InputSpec(
                "barrier", scenario.camera.period_ns, config.vision_latency_ns
            ),
            # asked for by the FSM at tick 0, needed from tick 1 (as the FSM does)
            "planner/plan": InputSpec("latched", 0, period),
        }
        outputs: dict[str, tuple[type, ...]] = {
            "controller/command": (JointCommand,),
            "controller/task_errors": (TaskErrors,),
            "controller/event": (Event,),
        }
        if self.free_flyer:  # the root's pose: what the humanoid's estimator reports
            inputs["sim/root_estimate"] = InputSpec("barrier", period, 0)
        if self.targets.acts_grippers:
            outputs["controller/gripper"] = (GripperCommand,)
        self.spec = ComponentSpec(
            name="controller", inputs=inputs, outputs=outputs, period_ns=period
        )

    def initial_state(self, seed: int) -> ControllerComponentState:
        del seed  # the controller draws no random numbers
        return ControllerComponentState(seen=(None,) * len(self.targets.image_sets))

    def step(
        self, state: State, inbox: Sequence[Message], now_ns: int
    ) -> tuple[State, list[Message]]:
        """One control tick: always one command and one TaskErrors, plus events."""
        state, events = self._absorb(state, inbox, now_ns)
        joint_state = _last(inbox, JointState)
        activation = _last(inbox, SegmentActivation)
        grippers: list[Message] = []
        if self.targets.acts_grippers:  # on leaving the part of the previous tick
            state, grippers = self._grippers(state, activation, now_ns)
            # One gripper message every tick (an empty gripper name: nothing to do), so the
            # simulator waits for it like for the joint command (DESIGN §4.3 barrier rule).
            grippers = grippers or [GripperCommand(header=stamp(now_ns), gripper="", close=False)]
        if joint_state is not None:
            state = replace(state, joint_names=joint_state.names)
        q, problem = None, "no joint state"
        if joint_state is not None:
            q, problem = self.layout.configuration_of(joint_state, _last(inbox, RootEstimate))
        if q is not None and self.free_flyer:
            state, q = self._on_support(state, activation, q)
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
            *grippers,
        ]

    def _absorb(
        self, state: State, inbox: Sequence[Message], now_ns: int
    ) -> tuple[State, list[Message]]:
        """Take new plans and vision results into the state."""
        events: list[Message] = []
        image_sets = self.targets.image_sets
        for message in inbox:
            if isinstance(message, ObjectPoses):
                seen = state.seen or (None,) * len(image_sets)
                seen = tuple(
                    absorb_object_poses(previous, message, names)
                    for previous, names in zip(seen, image_sets, strict=True)
                )
                state = replace(state, seen=seen)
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

    def _on_support(
        self, state: State, activation: SegmentActivation | None, q: FloatArray
    ) -> tuple[State, FloatArray]:
        """A humanoid's q in the plan's world; the support taken at a plan's first part tick."""
        support = state.support
        running = (
            activation is not None
            and not activation.stop
            and activation.part_index >= 0
            and state.trajectory is not None
            and np.isfinite(activation.t_plan_s)
        )
        if running and (support is None or support.plan_generation != state.plan_generation):
            assert activation is not None and state.trajectory is not None
            q_ref = state.trajectory.evaluate(self.robot.model, activation.t_plan_s).q
            new = take_support(
                self.robot, self.humanoid.sole_tasks, q, q_ref, state.plan_generation
            )
            old = None if support is None else support.anchor
            history = tuple(  # the configurations of the delay compensation, in the new world
                StampedConfiguration(
                    h.stamp_ns, tuple(reanchored(np.array(h.q), old, new.anchor).tolist())
                )
                for h in state.control.history
            )
            state = replace(state, support=new, control=replace(state.control, history=history))
            support = new
        if support is None:
            return state, q
        return state, anchored(q, support.anchor)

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
        open_loop = self.config.open_loop or activation.open_loop
        measured = not open_loop and measured_role(kind) is not None
        T_world_object = self._still_object_pose(state, activation.part_index)
        state, measurement, events = self._measurement(
            state, kind, part, T_world_object, measured, now_ns
        )
        lost = measured and measurement is None
        try:
            controller = self.parts.get(
                kind, part, open_loop=not measured or lost, T_world_object=T_world_object
            )
        except ControllerError as exc:
            return state, _PartResult(None, problem=f"part {activation.part_index}: {exc}"), events
        key = (state.plan_generation, activation.part_index)
        control = state.control
        if key != state.active:  # a held measurement belongs to its part's target
            control = replace(control, measurements=())
        point = trajectory.evaluate(self.robot.model, activation.t_plan_s)
        if state.support is not None and state.support.plan_generation == state.plan_generation:
            reference = Reference(
                point.q, point.v * activation.plan_rate, fixed=state.support.fixed_references()
            )
        else:
            reference = Reference(point.q, point.v * activation.plan_rate)
        control, command = controller.compute_command(
            control, q, reference, () if measurement is None else (measurement,), now_ns
        )
        state = replace(state, control=control, active=key)
        if self.targets.acts_grippers:
            gripper_part = (state.plan_generation, activation.part_index, activation.t_plan_s)
            state = replace(state, gripper_part=gripper_part)
        u: FloatArray | None = command.u
        if command.status == "invalid_input":
            return state, _PartResult(None, command.errors, "non-finite plan reference"), events
        if lost:
            u = None if self.config.on_measurement_loss == "stop" else u * self.config.slow_scale
        return state, _PartResult(u, command.errors), events

    def _still_object_pose(self, state: State, part_index: int) -> FloatArray | None:
        """The planned pose of the box while it lies on the table during a part (box flip)."""
        if not isinstance(self.targets, BoxFlipTargets) or state.plan is None:
            return None
        assert state.trajectory is not None
        try:
            return self._robot_side.placed_object_pose(
                self.targets, state.plan.parts, state.trajectory, part_index
            )
        except ControllerError:
            return None  # a place part with an unknown gripper: reported with its controller

    def _measurement(
        self,
        state: State,
        kind: str,
        part: PlanPart,
        T_world_object: FloatArray | None,
        measured: bool,
        now_ns: int,
    ) -> tuple[State, Measurement | None, list[Message]]:
        """The part's measured edge pose if fresh; lost / recovered events on a change."""
        role = measured_role(kind)
        if not measured or role is None:
            return state, None, []
        try:
            target = self.parts.target(kind, part, T_world_object)
        except ControllerError:
            target = None  # reported when the part's controller is built
        index = 0 if target is None else target.image_set
        seen = state.seen[index] if index < len(state.seen) else None
        age_ns = None if seen is None else now_ns - seen.stamp_ns
        fresh = age_ns is not None and 0 <= age_ns <= self.config.max_measurement_age_ns
        events: list[Message] = []
        if fresh == state.measurement_lost:
            event = "measurement_recovered" if fresh else "measurement_lost"
            age = "never seen" if age_ns is None else f"last seen {age_ns * 1e-6:.0f} ms ago"
            limit = self.config.max_measurement_age_ns * 1e-6
            values = {} if age_ns is None else {"age_ms": age_ns * 1e-6}
            message = f"{self.targets.seen_phrases[index]}: {age} (max {limit:.0f} ms)"
            events.append(Event(header=stamp(now_ns), kind=event, message=message, values=values))
            state = replace(state, measurement_lost=not fresh)
        if not fresh or seen is None or target is None:
            return state, None, events
        T = self._measured(state, seen, target)
        return state, Measurement(role, T, seen.stamp_ns), events

    def _measured(self, state: State, seen: SeenObjects, target: EdgeTarget) -> FloatArray:
        """The target's measured pose, computed once per image and target, not once per tick.

        A cache, not state: the entry keeps the `seen` it was computed from, so an identity
        check proves a hit, and a hit returns what the computation would (a robot-side frame's
        camera pose comes from the history entry of the image's own tick, which does not
        change while the image is fresh).
        """
        last = self._last_measured
        if last is not None and last[0] is seen and last[1] == target.key:
            return last[2]
        T_cam_frame = None
        if target.robot_frame is not None:
            T_cam_frame = self._robot_side.T_cam_frame_at(
                state.control.history, seen.stamp_ns, target.robot_frame
            )
        T = target.measurement.compute(seen, T_cam_frame)
        T.flags.writeable = False  # shared by the ticks of this image
        self._last_measured = (seen, target.key, T)
        return T

    def _grippers(
        self, state: State, activation: SegmentActivation | None, now_ns: int
    ) -> tuple[State, list[Message]]:
        """Close after a completed approach part, open after a completed place part.

        The FSM leaves an approach part for the next one only when the measured error has
        converged at its end (open loop: at its end), so "the next part is active and the
        last tick of this one was at its end" is the grasp moment. A run that stops (done,
        failed) moves no gripper, except after the plan's last part when it was completed.
        """
        generation, index, t_plan_s = state.gripper_part
        plan = state.plan
        if plan is None or index < 0 or generation != state.plan_generation:
            return state, []
        running = activation is not None and not activation.stop and activation.part_index >= 0
        now_index = activation.part_index if running and activation is not None else -1
        if now_index == index or index >= len(plan.parts):
            return state, []
        part = plan.parts[index]
        completed = t_plan_s >= part.t_end_s - 1e-9
        last = index == len(plan.parts) - 1 and activation is not None and activation.stop
        state = replace(state, gripper_part=(-1, -1, 0.0))
        if not completed or not (now_index == index + 1 or last):
            return state, []
        if part.kind not in ("approach", "place"):
            return state, []
        close = part.kind == "approach"
        return state, [
            GripperCommand(
                header=stamp(now_ns), gripper=part.gripper, close=close, handle=part.handle
            )
        ]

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
        bounds = compute_command_bounds(self._tables, q, self.library_config.limits)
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
