"""Controller synthesis: from the kind of a plan part's edge to the prioritised task list.

Paper §III-B: at most three levels, in decreasing priority,

1. the system-specific task — the mobile base follows its planned trajectory; a humanoid keeps
   its feet and centre of mass on the plan (quasi-static balance);
2. the edge-specific task — on edges between pre-grasp and grasp (in either direction: the
   approach, the insertion of the tool into a hole, the retreat out of it) the relative pose of
   the gripper w.r.t. the handle it approaches; on edges between grasp-placement and pre-place
   (placing and lifting) the relative pose of the held object w.r.t. the contact surface; both
   MEASURED by vision; none on other edges (transit, transfer);
3. the posture task — the actuated joints follow the plan.

``open_loop=True`` omits the measured task (the paper's comparison: the same plan, posture only).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal, NamedTuple

import numpy as np
import numpy.typing as npt

from components.controller.errors import InvalidControllerConfig, UnknownEdgeKind
from components.controller.tasks import (
    BaseTrajectoryTask,
    ComTask,
    FramePoseTask,
    ModelPass,
    PostureTask,
    ReferencePass,
    RelativePoseTask,
    Task,
)
from components.robot_model import RobotModel

TaskRole = Literal["system", "gripper_in_handle", "object_in_surface", "posture"]

GRIPPER_IN_HANDLE = "gripper_in_handle"
OBJECT_IN_SURFACE = "object_in_surface"

EDGE_KIND_ROLES: Mapping[str, tuple[TaskRole, ...]] = MappingProxyType(
    {
        "transit": ("system", "posture"),
        "transfer": ("system", "posture"),
        "approach": ("system", "gripper_in_handle", "posture"),
        "insert": ("system", "gripper_in_handle", "posture"),
        "retreat": ("system", "gripper_in_handle", "posture"),
        "place": ("system", "object_in_surface", "posture"),
        "lift": ("system", "object_in_surface", "posture"),
    }
)
"""Edge kind → task roles, highest priority first (one level per role)."""


@dataclass(frozen=True)
class PartFrames:
    """What the edge-specific task of a part relates, from the plan's part record.

    Attributes:
        gripper_frame: Robot frame of the gripper (for Tiago: the drill tip).
        T_world_handle: Pose of the handle (a hole of the part) in the world, 4x4 rows.
        object_frame: Robot frame rigidly attached to the held object (its planned grasp).
        T_world_surface: Pose of the contact surface in the world, 4x4 rows.
    """

    gripper_frame: str | None = None
    T_world_handle: tuple[tuple[float, ...], ...] | None = None
    object_frame: str | None = None
    T_world_surface: tuple[tuple[float, ...], ...] | None = None


@dataclass(frozen=True)
class SynthesisGains:
    """Gains λ of each role (1/s) and the base's heading correction (1/m). `system` is the
    planar base's; a humanoid's soles and CoM have theirs in `HumanoidFrames`."""

    system: float = 2.0
    edge: float = 2.0
    posture: float = 1.0
    base_lateral: float = 4.0


@dataclass(frozen=True)
class HumanoidFrames:
    """The humanoid system task: the sole frames held where they stand, and the CoM axes.

    Attributes:
        feet: Sole frames, each held by a pose task.
        com_axes: World axes of the CoM task.
        sole_gains: Gains of the soles' error rows (1/s): x, y, z in the sole frame, then
            its rotations. Zero on the positions: joint commands cannot slide a sole on the
            ground, so a position error of the model's sole (encoder offsets seen through a
            leaning pelvis, a millimetre slide) is not fed back; fed back, the QP "corrects"
            it with the uncommandable root velocity and the joints get commands for a motion
            that never happens (measured: the place servo then held a steady 4 mm error,
            seed 1; with the height fed back, seed 8's approach held 4.3 mm). Those rows
            stay (sole velocity zero). A sole that tips is put back flat by the ankles:
            without the rotation feedback seed 3 rocked on its feet while placing (sole
            pitch ±6°). At 0.5/s, as low as `com_gain` and for its reason: at 2/s the soles'
            roll (±3 mrad, in phase on both feet) kept the robot rocking at 2 Hz, CoM ±2 mm
            (median of seeds 0-9's largest sway 1.9 mm at 2/s, 0.6 mm at 0.5/s).
        com_gain: Gain of the CoM task (1/s). Low, because the measured CoM includes the
            robot's rocking on its stiff but finite drives and soles: a lightly damped mode
            at about 2.2 Hz (ω ≈ 14 rad/s) while an arm holds the box out. Fed back through
            the integrated drive targets, a gain λ on one such mode of damping ratio ζ is
            stable only for λ < 2ζω / (1 − 4ζ²). At 2/s the half turn rocked the robot ever
            harder (growth 0.5/s, so ζ ≈ 0.04 and the bound ≈ 1/s; CoM ±19 mm, a sole
            sliding 9 mm) until a sole left the floor: seeds 0 and 8, once PhysX had the right
            arm's true collision meshes. The plan's CoM velocity is fed forward, so the
            feedback only has slow errors to remove (encoder offsets).
        edge_max_correction: (m/s, rad/s) bounds of the measured edge task's correction
            (its −λe, scaled down as a whole). Every configuration of the plan is balanced
            quasi-statically, so the servo must not swing the arm: a slip of 10° seen at once
            asks for 0.34 rad/s at λ = 2/s, and the regrasp scenario's seed 3, leaning 53°
            over the table, tipped backwards when its lift did that. At 0.05 rad/s the same
            slip is corrected in 3.4 s.
    """

    feet: tuple[str, ...] = ("left_sole_link", "right_sole_link")
    com_axes: tuple[int, ...] = (0, 1, 2)
    sole_gains: tuple[float, float, float, float, float, float] = (0.0, 0.0, 0.0, 0.5, 0.5, 0.5)
    com_gain: float = 0.5
    edge_max_correction: tuple[float, float] = (0.02, 0.05)

    @property
    def sole_tasks(self) -> tuple[tuple[str, str], ...]:
        """(task name, sole frame) of each foot; the FSM watches these names' errors."""
        return tuple((f"foot_{frame}", frame) for frame in self.feet)


def build_controller(
    robot: RobotModel,
    part_kind: str,
    frames: PartFrames = PartFrames(),
    *,
    open_loop: bool = False,
    gains: SynthesisGains = SynthesisGains(),
    humanoid: HumanoidFrames = HumanoidFrames(),
) -> tuple[tuple[Task, ...], ...]:
    """The levels of the controller of one plan part.

    Args:
        robot: Robot model.
        part_kind: Edge kind of the part (a key of `EDGE_KIND_ROLES`).
        frames: Frames of the edge-specific task (needed for approach/place kinds).
        open_loop: Omit the measured edge-specific task.
        gains: Task gains.
        humanoid: Feet and CoM of a free-flyer robot's system task.

    Returns:
        Levels in decreasing priority, each a tuple of tasks; empty levels are dropped.

    Raises:
        UnknownEdgeKind: If the kind is not in the table.
        InvalidControllerConfig: If the frames the kind needs are missing.
    """
    if part_kind not in EDGE_KIND_ROLES:
        raise UnknownEdgeKind(part_kind, EDGE_KIND_ROLES)
    levels = []
    # one kinematics pass at q and one at the plan's (q_ref, v_ref) for all the tasks
    passes = _Passes(ModelPass(robot.model), ReferencePass(robot.model))
    for role in EDGE_KIND_ROLES[part_kind]:
        if open_loop and role in (GRIPPER_IN_HANDLE, OBJECT_IN_SURFACE):
            continue
        level = _build_role(robot, role, frames, gains, humanoid, passes)
        if level:
            levels.append(level)
    return tuple(levels)


def _build_role(
    robot: RobotModel,
    role: TaskRole,
    frames: PartFrames,
    gains: SynthesisGains,
    humanoid: HumanoidFrames,
    passes: _Passes,
) -> tuple[Task, ...]:
    if role == "posture":
        return (PostureTask(robot, gain=gains.posture),)
    if role == "system":
        return _system_tasks(robot, gains, humanoid, passes)
    if role == GRIPPER_IN_HANDLE:
        frame, target, what = frames.gripper_frame, frames.T_world_handle, "gripper/handle"
    else:
        frame, target, what = frames.object_frame, frames.T_world_surface, "object/surface"
    if frame is None or target is None:
        raise InvalidControllerConfig(f"role {role!r} needs the {what} frames, got {frames}")
    return (
        RelativePoseTask(
            robot,
            role,
            frame,
            T_world_target=_matrix(target),
            measured=True,
            gain=gains.edge,
            model_pass=passes.model,
            max_correction=humanoid.edge_max_correction if _is_humanoid(robot) else None,
            reference_pass=passes.reference,
        ),
    )


class _Passes(NamedTuple):
    """The kinematics passes a part's tasks share."""

    model: ModelPass  # at q
    reference: ReferencePass  # at the plan's (q_ref, v_ref)


def _is_humanoid(robot: RobotModel) -> bool:
    return robot.spec.base == "free_flyer"


def _system_tasks(
    robot: RobotModel, gains: SynthesisGains, humanoid: HumanoidFrames, passes: _Passes
) -> tuple[Task, ...]:
    if robot.spec.base == "planar":
        return (BaseTrajectoryTask(robot, gain=gains.system, lateral_gain=gains.base_lateral),)
    if _is_humanoid(robot):
        feet = tuple(
            FramePoseTask(
                robot,
                task_name,
                frame,
                row_gains=humanoid.sole_gains,
                model_pass=passes.model,
                reference_pass=passes.reference,
            )
            for task_name, frame in humanoid.sole_tasks
        )
        com = ComTask(
            robot,
            axes=humanoid.com_axes,
            gain=humanoid.com_gain,
            model_pass=passes.model,
            reference_pass=passes.reference,
        )
        return (*feet, com)
    return ()


def _matrix(rows: tuple[tuple[float, ...], ...]) -> npt.NDArray[np.float64]:
    return np.array(rows, dtype=np.float64)
