"""The box-flip simulator's own bus messages, read from a `BoxFlipWorld`.

Joint state and images are Tiago's (`sim/bus_messages.py`); what a humanoid adds is its
root: the estimate the robot reports (`RootEstimate`, with the localisation fault) and the
truth for evaluation (`GroundTruth` with the root, box, table, handles, grippers and camera;
`HumanoidTruth` with tilt, centre of mass and grasp). Every float is a Python float.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from bus_schemas import (
    GroundTruth,
    HumanoidTruth,
    NamedPose,
    Pose,
    Pose2D,
    RootEstimate,
    SampledFaults,
)
from components.runtime.contract import stamp
from sim.box_flip_world import BoxFlipWorld
from sim.bus_messages import (
    CAMERA_NAME,
    WORLD_FRAME,
    _contact,
    _floats,
    camera_fault_details,
)
from sim.ground_truth import ToolContact

GRIPPER_LINKS = ("gripper_left_base_link", "gripper_right_base_link")
ROOT_NAME = "root"


def _vector(v: npt.ArrayLike) -> tuple[float, float, float]:
    x, y, z = (float(c) for c in np.asarray(v, dtype=np.float64))
    return (x, y, z)


def _planar(T: npt.NDArray[np.float64]) -> Pose2D:
    return Pose2D(x_m=float(T[0, 3]), y_m=float(T[1, 3]), yaw_rad=math.atan2(T[1, 0], T[0, 0]))


def root_estimate(world: BoxFlipWorld, now_ns: int) -> RootEstimate:
    """What the robot's state estimator reports: root pose and twist, localisation fault on."""
    v, w = world.root_velocity_estimate()
    return RootEstimate(
        header=stamp(now_ns),
        frame=world.root_link,
        pose=Pose.from_matrix(world.T_world_root_estimate()),
        linear_velocity_m_s=_vector(v),
        angular_velocity_rad_s=_vector(w),
    )


def object_poses(world: BoxFlipWorld) -> tuple[NamedPose, ...]:
    """True world poses: the root (``root``), the box, the table, each handle
    (``handle:<name>``), each gripper's grasp frame (``gripper:<link>``), the camera
    (``camera:head``)."""
    box, T_box = world.task.box, world.T_world_box()
    frames = [
        (ROOT_NAME, world.T_world_root()),
        (box.name, T_box),
        (world.task.surface.name, world.T_world_surface()),
        *((f"handle:{h.name}", T_box @ h.pose.matrix()) for h in box.handles),
        *((f"gripper:{link}", world.T_world_grasp(link)) for link in GRIPPER_LINKS),
        (f"camera:{CAMERA_NAME}", world.T_world_camera()),
    ]
    return tuple(
        NamedPose(name=name, frame=WORLD_FRAME, pose=Pose.from_matrix(T)) for name, T in frames
    )


def ground_truth(
    world: BoxFlipWorld, contacts: tuple[ToolContact, ...], now_ns: int
) -> GroundTruth:
    """The true state at a tick: root projection, joints, poses, the box's contacts.

    Args:
        world: The world, after the tick's physics steps.
        contacts: The box's contacts of the tick (strongest step per body).
        now_ns: The tick's time.
    """
    box = world.task.box.name
    return GroundTruth(
        header=stamp(now_ns),
        base_pose=_planar(world.T_world_root()),
        joint_positions_rad=_floats(world.robot.joint_positions()),
        objects=object_poses(world),
        contacts=tuple(_contact(box, c) for c in contacts if c.points_world_m),
    )


def humanoid_truth(world: BoxFlipWorld, now_ns: int) -> HumanoidTruth:
    """The true balance (root, tilt, centre of mass) and grasp state at a tick."""
    held = world.held
    return HumanoidTruth(
        header=stamp(now_ns),
        root_pose=Pose.from_matrix(world.T_world_root()),
        tilt_rad=world.root_tilt_rad(),
        com_m=_vector(world.com_world()),
        held_by=world.held_by or "",
        held_object=world.task.box.name if held is not None else "",
        held_handle=world.held_handle or "",
        T_gripper_object=None if held is None else Pose.from_matrix(held.relative_pose()),
    )


def sampled_faults(world: BoxFlipWorld, now_ns: int) -> SampledFaults:
    """The faults drawn for the run: root localisation, the slip (as the held object's
    offset, `tool_offset`), encoders; table offset, slip and camera in `details`."""
    f, b, slip = world.faults, world.box_faults, world.scenario.faults.object_slip
    T_slip = np.array(b.T_slip)
    cos = (np.trace(T_slip[:3, :3]) - 1.0) / 2.0
    dx, dy, dyaw = b.surface_offset
    details = {
        **camera_fault_details(world),
        "surface_dx_m": dx,
        "surface_dy_m": dy,
        "surface_dyaw_rad": dyaw,
        "slip_translation_m": float(np.linalg.norm(T_slip[:3, 3])),
        "slip_rotation_rad": float(np.arccos(np.clip(cos, -1.0, 1.0))),
        "slip_drift_m_s": slip.drift_m_s if slip.enabled else 0.0,
        "slip_drift_max_m": slip.drift_max_m if slip.enabled else 0.0,
        "slip_drift_x": b.drift_direction[0],
        "slip_drift_y": b.drift_direction[1],
        "slip_drift_z": b.drift_direction[2],
    }
    return SampledFaults(
        header=stamp(now_ns),
        base_offset=Pose2D(
            x_m=float(f.base_offset[0]),
            y_m=float(f.base_offset[1]),
            yaw_rad=float(f.base_offset[2]),
        ),
        tool_offset=Pose.from_matrix(T_slip),
        encoder_offsets_rad=_floats(f.encoder_offsets),
        details={k: float(v) for k, v in details.items()},
    )
