"""The simulator's bus messages, read from a `World`: joint state, ground truth, faults, images.

`joint_state`, `camera_image` and the camera part of the faults read only what a
`BoxFlipWorld` has too, so the box flip reuses them (`sim/box_flip_messages.py`).

Every float is a Python float (so equal values encode to equal bytes); headers are stamped
with the tick's simulation time and completed by the runtime.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from bus_schemas import (
    CameraImage,
    CameraIntrinsics,
    Contact,
    GroundTruth,
    JointState,
    NamedPose,
    Pose,
    Pose2D,
    SampledFaults,
    from_numpy,
)
from components.runtime.contract import stamp
from components.scenario.objects import Part
from sim.base import PlanarPose
from sim.box_flip_world import BoxFlipWorld
from sim.ground_truth import ToolContact
from sim.world import World

WORLD_FRAME = "world"
CAMERA_NAME = "head"


def _floats(values: npt.ArrayLike) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(values, dtype=np.float64).ravel())


def _pose2d(pose: PlanarPose) -> Pose2D:
    return Pose2D(x_m=float(pose.x_m), y_m=float(pose.y_m), yaw_rad=float(pose.yaw_rad))


def joint_state(world: World | BoxFlipWorld, now_ns: int) -> JointState:
    """What the robot measures: encoders (with offsets), velocities, odometry (with its error)."""
    v, w = world.base_velocity()
    return JointState(
        header=stamp(now_ns),
        names=tuple(world.robot.joint_names),
        positions_rad=_floats(world.encoder_positions()),
        velocities_rad_s=_floats(world.joint_velocities()),
        base_odometry=_pose2d(world.odometry()),
        base_linear_m_s=float(v),
        base_angular_rad_s=float(w),
    )


def object_poses(world: World) -> tuple[NamedPose, ...]:
    """True world poses: the bit tip, the tool, the part, each hole (``hole:<name>``), the
    camera's optical frame (``camera:head``)."""
    s = world.scenario
    moving = (
        (s.tool.tip_frame, world.T_world_tip()),
        (s.tool.name, world.T_world_tool()),
    )
    tip, tool = (NamedPose(name=n, frame=WORLD_FRAME, pose=Pose.from_matrix(T)) for n, T in moving)
    camera = NamedPose(
        f"camera:{CAMERA_NAME}", WORLD_FRAME, Pose.from_matrix(world.T_world_camera())
    )
    return (tip, tool, *_part_poses(s.part), camera)


# id(part) -> (part, its poses); the part is kept so that its id cannot be reused. By
# identity: hashing the (frozen, nested) part every tick cost more than the conversion.
_PART_POSES: dict[int, tuple[Part, tuple[NamedPose, ...]]] = {}


def _part_poses(part: Part) -> tuple[NamedPose, ...]:
    """The part and its holes, which stand still: converted once per part, not every tick
    (a sixth of the simulator's own time per tick without rendering)."""
    cached = _PART_POSES.get(id(part))
    if cached is not None and cached[0] is part:
        return cached[1]
    frames = [
        (part.name, part.pose.matrix()),
        *((f"hole:{h.name}", part.T_world_hole(h.name)) for h in part.holes),
    ]
    poses = tuple(
        NamedPose(name=name, frame=WORLD_FRAME, pose=Pose.from_matrix(T)) for name, T in frames
    )
    _PART_POSES[id(part)] = (part, poses)
    return poses


def _contact(tool: str, contact: ToolContact) -> Contact:
    point = np.mean(np.asarray(contact.points_world_m, dtype=np.float64), axis=0)
    return Contact(
        body_a=tool,
        body_b=contact.body,
        force_n=float(contact.force_n),
        point_m=(float(point[0]), float(point[1]), float(point[2])),
    )


def ground_truth(world: World, contacts: tuple[ToolContact, ...], now_ns: int) -> GroundTruth:
    """The true state at a tick.

    Args:
        world: The world, after the tick's physics steps.
        contacts: The tool's contacts of the tick (strongest step per body).
        now_ns: The tick's time.
    """
    tool = world.scenario.tool.name
    return GroundTruth(
        header=stamp(now_ns),
        base_pose=_pose2d(world.true_base_pose()),
        joint_positions_rad=_floats(world.robot.joint_positions()),
        objects=object_poses(world),
        contacts=tuple(_contact(tool, c) for c in contacts if c.points_world_m),
    )


def camera_fault_details(world: World | BoxFlipWorld) -> dict[str, float]:
    """The camera and image faults of the run: reported and true intrinsics, noise, drops."""
    f, s = world.faults, world.scenario.faults
    fx, fy, cx, cy = f.reported_intrinsics
    tfx, tfy, tcx, tcy = world.scenario.camera.intrinsics()
    return {
        "camera_reported_fx_px": fx,
        "camera_reported_fy_px": fy,
        "camera_reported_cx_px": cx,
        "camera_reported_cy_px": cy,
        "camera_true_fx_px": tfx,
        "camera_true_fy_px": tfy,
        "camera_true_cx_px": tcx,
        "camera_true_cy_px": tcy,
        "image_noise_sigma": s.image_noise.sigma if s.image_noise.enabled else 0.0,
        "dropped_frame_probability": (
            s.dropped_frames.probability if s.dropped_frames.enabled else 0.0
        ),
    }


def sampled_faults(world: World, now_ns: int) -> SampledFaults:
    """The faults drawn for the run (base, tool, encoders; camera and image in `details`)."""
    f, s = world.faults, world.scenario.faults
    details = {**camera_fault_details(world), "tag_occlusions": float(len(s.tag_occlusions))}
    return SampledFaults(
        header=stamp(now_ns),
        base_offset=Pose2D(
            x_m=float(f.base_offset[0]),
            y_m=float(f.base_offset[1]),
            yaw_rad=float(f.base_offset[2]),
        ),
        tool_offset=Pose.from_matrix(np.array(f.T_tool_offset)),
        encoder_offsets_rad=_floats(f.encoder_offsets),
        details={k: float(v) for k, v in details.items()},
    )


def camera_image(
    world: World | BoxFlipWorld, pixels: npt.NDArray[np.uint8] | None, now_ns: int
) -> CameraImage:
    """A head-camera frame with the REPORTED intrinsics; `pixels` None: an explicit drop."""
    c = world.scenario.camera
    fx, fy, cx, cy = world.reported_intrinsics()
    return CameraImage(
        header=stamp(now_ns),
        camera=CAMERA_NAME,
        frame=c.frame,
        encoding="rgb8",
        width_px=c.width_px,
        height_px=c.height_px,
        intrinsics=CameraIntrinsics(
            fx_px=float(fx), fy_px=float(fy), cx_px=float(cx), cy_px=float(cy)
        ),
        pixels=None if pixels is None else from_numpy(pixels, np.uint8),
        dropped=pixels is None,
    )
