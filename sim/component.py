"""The simulator as a bus component: the SAPIEN world of a scenario, ticking at the control rate.

One component for both tasks, on the same topics: a deburring scenario runs Tiago's `World`,
a box flip runs `BoxFlipWorld` (Talos standing at the table). The box flip adds what a
free-floating robot has and Tiago has not: `sim/root_estimate` (the root pose its estimator
reports, with the localisation fault) and `sim/humanoid_truth` (tilt, centre of mass, grasp);
its `controller/gripper` commands grasp and release the box (`sim/box_flip_gripper.py`).
Talos' root is not commanded: a command's base velocities are clipped to zero.

Tick k (at ``k * control_period``): the inbox holds command(k-1) (barrier input, lag one
tick); the world integrates it over one tick (``steps_per_tick`` physics steps), then the
step publishes state(k). Tick 0 integrates nothing and publishes the initial state (and the
sampled faults); a tick without a command applies the zero command.

Determinism, not purity: the world lives in PhysX, which cannot be put into an encodable
state. The `World` is kept on the component instance; everything else that matters (the
tick count, counters) is in `SimState`. With the same seed and the same commands from tick
0, outputs are byte-identical; steps must run in order from `initial_state` (replaying the
sim means re-running it from tick 0), and a step out of order raises `SimError`.
"""

from __future__ import annotations

import atexit
import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, replace

from bus_schemas import (
    CameraImage,
    Event,
    GripperCommand,
    GroundTruth,
    HumanoidTruth,
    JointCommand,
    JointState,
    Message,
    RootEstimate,
    SampledFaults,
)
from components.robot_model import build_robot_model
from components.runtime.contract import ComponentError, ComponentSpec, InputSpec, stamp
from components.scenario import Scenario
from components.scenario.for_component import scenario_for
from components.scenario.task import BoxFlipTask
from sim import box_flip_messages, bus_messages
from sim.base import DiffDriveLimits
from sim.box_flip_gripper import apply_gripper
from sim.box_flip_world import BoxFlipWorld
from sim.command_intake import CommandCheck, check_command
from sim.errors import SimError
from sim.ground_truth import ToolContact
from sim.head_camera import PendingFrame
from sim.viewer import SceneViewer
from sim.world import World

NO_BASE = DiffDriveLimits(v_m_s=0.0, w_rad_s=0.0)  # a humanoid's root moves by its legs only


@dataclass(frozen=True)
class SimConfig:
    """Configuration of the simulator component.

    Attributes:
        scenario: Path of the scenario file.
        publish_ground_truth_every: Publish `sim/ground_truth` every this many ticks (≥ 1).
        image_width_px: Override of the camera width (reduced runs); the intrinsics follow.
        image_height_px: Override of the camera height.
        render: Mount and render the head camera (False: no `sim/image` output at all).
        shader: Camera shader, ``minimal`` (8-bit, fast) or ``default``.
        viewer: Open a SAPIEN viewer window (needs a display).
        image_delay_ticks: A camera frame is published this many ticks after it is taken,
            stamped when it was taken: the renderer works while the lockstep goes on (in
            line, every frame held the whole system for the ~20 ms of a software render).
            Below the frame period; the controller waits for vision results 100 ms old, so
            nothing downstream sees a difference. 0 with the viewer (it renders every tick).
    """

    scenario: str
    publish_ground_truth_every: int = 1
    image_width_px: int | None = None
    image_height_px: int | None = None
    render: bool = True
    shader: str = "minimal"
    viewer: bool = False
    image_delay_ticks: int = 4


@dataclass(frozen=True)
class SimState:
    """Everything of the sim's state that is not in PhysX.

    Attributes:
        tick: Index of the next tick to run (the world is at tick ``tick - 1``).
        rejected_commands: Commands rejected so far (bad names, length, values).
        clipped_ticks: Ticks whose command was clipped to the velocity limits.
        clipping: Whether the last tick's command was clipped (events mark the onset).
        frames: Camera frames taken (dropped ones included).
        dropped_frames: Frames published as dropped.
    """

    tick: int = 0
    rejected_commands: int = 0
    clipped_ticks: int = 0
    clipping: bool = False
    frames: int = 0
    dropped_frames: int = 0


def _load(config: SimConfig) -> Scenario:
    scenario = scenario_for("sim", config.scenario, tasks=("deburring", "box_flip"))
    if config.publish_ground_truth_every < 1:
        raise ComponentError("sim: publish_ground_truth_every must be >= 1")
    camera = scenario.camera
    width = config.image_width_px or camera.width_px
    height = config.image_height_px or camera.height_px
    if width < 1 or height < 1:
        raise ComponentError(f"sim: image size {width}x{height} must be positive")
    camera = dataclasses.replace(camera, width_px=width, height_px=height)
    return dataclasses.replace(scenario, camera=camera)


class SimComponent:
    """The simulated world on the bus (name ``sim``)."""

    Config = SimConfig

    def __init__(self, config: SimConfig) -> None:
        """Load the scenario and the robot model; the world is built by `initial_state`."""
        self.config = config
        self.scenario = _load(config)
        self.robot_model = build_robot_model(self.scenario.robot_spec())
        timing, camera = self.scenario.timing, self.scenario.camera
        self.period_ns = timing.control_period_ns
        if camera.period_ns % self.period_ns:
            raise ComponentError(
                f"sim: camera period {camera.period_ns} ns is not a whole number of ticks"
            )
        frame_ticks = camera.period_ns // self.period_ns
        if not 0 <= config.image_delay_ticks < frame_ticks:
            raise ComponentError(
                f"sim: image_delay_ticks must be in [0, {frame_ticks}) (the frame period), "
                f"got {config.image_delay_ticks}"
            )
        self.image_delay_ticks = 0 if config.viewer else config.image_delay_ticks
        outputs: dict[str, tuple[type, ...]] = {
            "sim/joint_state": (JointState,),
            "sim/ground_truth": (GroundTruth,),
            "sim/faults": (SampledFaults,),
            "sim/event": (Event,),
        }
        if config.render:
            outputs["sim/image"] = (CameraImage,)
        self.box_flip = isinstance(self.scenario.task, BoxFlipTask)
        if self.box_flip:
            outputs["sim/root_estimate"] = (RootEstimate,)
            outputs["sim/humanoid_truth"] = (HumanoidTruth,)
        # A humanoid's controller sends a gripper message every tick (barrier, like the
        # command); Tiago's sends none (the drill is held rigidly), so it is not waited for.
        gripper = (
            InputSpec("barrier", self.period_ns, self.period_ns)
            if self.box_flip
            else InputSpec("async", 0, self.period_ns)
        )
        self.spec = ComponentSpec(
            name="sim",
            inputs={
                "controller/command": InputSpec("barrier", self.period_ns, self.period_ns),
                "controller/gripper": gripper,
            },
            outputs=outputs,
            period_ns=self.period_ns,
        )
        self.world: World | BoxFlipWorld | None = None
        self._viewer: SceneViewer | None = None
        self._world_tick = 0
        self._pending: tuple[int, PendingFrame] | None = None  # (tick to publish it, frame)
        atexit.register(self.close)  # the live runner has no stop hook: delete the assets

    def initial_state(self, seed: int) -> SimState:
        """Build a fresh world for `seed` (closing any previous one) at tick 0."""
        self.close()
        make = BoxFlipWorld if self.box_flip else World
        self.world = make(
            self.scenario,
            seed,
            render=self.config.render,
            shader=self.config.shader,
            robot_model=self.robot_model,
        )
        if self.config.viewer:
            self._viewer = SceneViewer(self.world.scene)
        self._world_tick = 0
        self._pending = None
        return SimState()

    def close(self) -> None:
        """Release the world (its scene and generated assets)."""
        if self._pending is not None and self._pending[1].render is not None:
            self._pending[1].render.finish()  # the scene must outlive a picture in flight
        self._pending = None
        if self.world is not None:
            self.world.close()
        self.world, self._viewer = None, None

    def _check_order(self, state: SimState, now_ns: int) -> World | BoxFlipWorld:
        if self.world is None:
            raise SimError("sim: step before initial_state")
        if now_ns != state.tick * self.period_ns or state.tick != self._world_tick:
            raise SimError(
                f"sim: step for t={now_ns} ns with state at tick {state.tick} while the world "
                f"is at tick {self._world_tick}: the sim is deterministic, not pure; run its "
                "ticks in order from initial_state"
            )
        return self.world

    def step(
        self, state: SimState, inbox: Sequence[Message], now_ns: int
    ) -> tuple[SimState, list[Message]]:
        """Integrate command(k-1) over one tick (none at tick 0), publish state(k)."""
        world = self._check_order(state, now_ns)
        grippers = [m for m in inbox if isinstance(m, GripperCommand)]
        outputs = self._gripper_events(world, grippers, now_ns)
        contacts: tuple[ToolContact, ...] = ()
        if state.tick > 0:
            commands = [m for m in inbox if isinstance(m, JointCommand)]
            check = check_command(
                commands[-1] if commands else None,
                tuple(world.robot.joint_names),
                tuple(float(v) for v in world.robot.velocity_limit),
                NO_BASE if isinstance(world, BoxFlipWorld) else world.base_limits,
            )
            state, events = _account(state, check, now_ns)
            outputs += events
            if isinstance(world, BoxFlipWorld):
                world.command(check.velocities)
            else:
                world.command(check.velocities, check.base_linear_m_s, check.base_angular_rad_s)
            contacts = world.step_tick(collect_contacts=True)
        self._world_tick += 1
        outputs += self._tick_messages(world, state.tick, contacts, now_ns)
        return self._finish(world, state, outputs, now_ns)

    @staticmethod
    def _gripper_events(
        world: World | BoxFlipWorld, commands: Sequence[GripperCommand], now_ns: int
    ) -> list[Message]:
        """Box flip: gripper commands act on the world at tick k-1, before command(k-1) is
        integrated (as the controller saw it). Tiago holds the drill rigidly: an event."""
        if not isinstance(world, BoxFlipWorld):
            return [_gripper_event(m, now_ns) for m in commands]
        events = (apply_gripper(world, m, now_ns) for m in commands)
        return [e for e in events if e is not None]

    def _tick_messages(
        self,
        world: World | BoxFlipWorld,
        tick: int,
        contacts: tuple[ToolContact, ...],
        now_ns: int,
    ) -> list[Message]:
        """State every tick, ground truth every n-th, the sampled faults at tick 0."""
        truth_due = tick % self.config.publish_ground_truth_every == 0
        out: list[Message] = [bus_messages.joint_state(world, now_ns)]
        if isinstance(world, BoxFlipWorld):
            out.append(box_flip_messages.root_estimate(world, now_ns))
            if truth_due:
                out.append(box_flip_messages.ground_truth(world, contacts, now_ns))
                out.append(box_flip_messages.humanoid_truth(world, now_ns))
            if tick == 0:
                out.append(box_flip_messages.sampled_faults(world, now_ns))
            return out
        if truth_due:
            out.append(bus_messages.ground_truth(world, contacts, now_ns))
        if tick == 0:
            out.append(bus_messages.sampled_faults(world, now_ns))
        return out

    def _finish(
        self,
        world: World | BoxFlipWorld,
        state: SimState,
        outputs: list[Message],
        now_ns: int,
    ) -> tuple[SimState, list[Message]]:
        """The camera frame taken `image_delay_ticks` ago, a new one when due, the viewer,
        the next tick."""
        if self._pending is not None and self._pending[0] == state.tick:
            outputs.append(self._published_frame(world, self._pending[1]))
            self._pending = None
        if self.config.render and world.camera_due():
            frame = world.start_frame()
            state = replace(
                state,
                frames=state.frames + 1,
                dropped_frames=state.dropped_frames + (frame.render is None),
            )
            if self.image_delay_ticks == 0:
                outputs.append(self._published_frame(world, frame))
            else:
                self._pending = (state.tick + self.image_delay_ticks, frame)
        if self._viewer is not None:
            self._viewer.tick()
        return replace(state, tick=state.tick + 1), outputs

    @staticmethod
    def _published_frame(world: World | BoxFlipWorld, frame: PendingFrame) -> CameraImage:
        return bus_messages.camera_image(world, world.finish_frame(frame), frame.stamp_ns)


def _account(state: SimState, check: CommandCheck, now_ns: int) -> tuple[SimState, list[Event]]:
    """Count a rejected or clipped command; events for a rejection and a clipping onset."""
    events = []
    if check.rejected:
        events.append(
            Event(
                header=stamp(now_ns),
                kind="command_rejected",
                message=f"controller/command rejected, zero command applied: {check.rejected}",
            )
        )
        state = replace(state, rejected_commands=state.rejected_commands + 1)
    clipping = bool(check.clipped)
    if clipping and not state.clipping:
        names = ", ".join(n for n, _ in check.clipped)
        events.append(
            Event(
                header=stamp(now_ns),
                kind="command_clipped",
                message=f"command clipped to the velocity limits: {names}",
                values=dict(check.clipped),
            )
        )
    return replace(state, clipping=clipping, clipped_ticks=state.clipped_ticks + clipping), events


def _gripper_event(command: GripperCommand, now_ns: int) -> Event:
    action = "close" if command.close else "open"
    return Event(
        header=stamp(now_ns),
        kind="gripper_ignored",
        message=(
            f"gripper {command.gripper!r} {action} on {command.handle!r} ignored: attach/detach "
            "is not simulated yet (the tool is held rigidly)"
        ),
    )
