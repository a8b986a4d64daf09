"""One representative instance of every message type: the golden samples and test fixtures."""

from __future__ import annotations

from collections.abc import Callable
from typing import Final

import numpy as np

from bus_schemas.control import (
    GripperCommand,
    JointCommand,
    JointState,
    RootEstimate,
    TaskError,
    TaskErrors,
)
from bus_schemas.execution import FsmState, SegmentActivation
from bus_schemas.geometry import NamedPose, Pose, Pose2D
from bus_schemas.header import Header, MsgRef
from bus_schemas.messages import Message, tag_of
from bus_schemas.ndarray import from_numpy
from bus_schemas.planning import Plan, PlanFailed, PlanPart, PlanRequest, Trajectory
from bus_schemas.runtime import ComponentStats, Event, Fault, KeyCounters, StepTrace
from bus_schemas.sim import Contact, GroundTruth, HumanoidTruth, SampledFaults
from bus_schemas.vision import (
    CameraImage,
    CameraIntrinsics,
    ObjectPose,
    ObjectPoses,
    TagDetection,
    TagDetections,
)

_H = Header(stamp_ns=1_250_000_000, seq=7, source="sample")
_POSE = Pose(
    position_m=(0.1, -0.2, 0.9), quaternion_xyzw=(0.0, 0.0, 0.38268343236508984, 0.9238795325112867)
)
_NAMES = ("torso_lift_joint", "arm_1_joint")
_K = CameraIntrinsics(fx_px=554.25, fy_px=554.25, cx_px=319.5, cy_px=239.5, distortion=(0.0,) * 5)


def _plan() -> Plan:
    times = np.array([0.0, 0.5, 1.0])
    q = np.zeros((3, 4)) + np.arange(3.0)[:, None] * 0.1
    return Plan(
        header=_H,
        request_id=3,
        trajectory=Trajectory(
            times_s=from_numpy(times),
            q=from_numpy(q),
            v=from_numpy(np.ones((3, 3))),
            joint_names=_NAMES,
        ),
        parts=(
            PlanPart(
                t_start_s=0.0,
                t_end_s=1.0,
                edge="approach hole_1",
                kind="approach",
                gripper="drill/tip",
                handle="part/hole_1",
                object="part",
            ),
        ),
        planning_iterations=42,
    )


SAMPLES: Final[dict[str, Callable[[], Message]]] = {
    tag_of(f().__class__): f
    for f in (
        lambda: JointState(
            header=_H,
            names=_NAMES,
            positions_rad=(0.15, -1.1),
            velocities_rad_s=(0.0, 0.25),
            base_odometry=Pose2D(x_m=1.0, y_m=-0.5, yaw_rad=0.3),
        ),
        lambda: JointCommand(
            header=_H,
            names=_NAMES,
            velocities_rad_s=(0.01, -0.2),
            base_linear_m_s=0.1,
            base_angular_rad_s=-0.05,
        ),
        lambda: TaskErrors(
            header=_H,
            part_index=2,
            tasks=(
                TaskError(
                    name="tool_wrt_hole",
                    level=1,
                    error=(0.01, 0.0, 0.0, 0.0, 0.0, 0.02),
                    linear_norm=0.01,
                    angular_norm=0.02,
                    measured=True,
                ),
            ),
        ),
        lambda: GripperCommand(header=_H, gripper="left", close=True, handle="box/top"),
        lambda: CameraImage(
            header=_H,
            camera="head",
            frame="xtion_rgb_optical_frame",
            encoding="rgb8",
            width_px=4,
            height_px=2,
            intrinsics=_K,
            pixels=from_numpy(np.arange(24, dtype=np.uint8).reshape(2, 4, 3)),
        ),
        lambda: TagDetections(
            header=_H,
            camera="head",
            detections=(
                TagDetection(
                    tag_id=3,
                    corners_px=((1.0, 2.0), (3.0, 2.0), (3.0, 4.0), (1.0, 4.0)),
                    decision_margin=55.5,
                ),
            ),
            unknown_ids=(17,),
        ),
        lambda: ObjectPoses(
            header=_H,
            camera="head",
            frame="xtion_rgb_optical_frame",
            objects=(
                ObjectPose(
                    name="part",
                    T_camera_object=_POSE,
                    reprojection_rms_px=0.2,
                    n_tags=2,
                    tag_ids=(0, 1),
                ),
            ),
        ),
        lambda: PlanRequest(header=_H, request_id=3, scenario_toml="[robot]\n", seed=1),
        _plan,
        lambda: PlanFailed(header=_H, request_id=3, reason="out of reach", subject="hole_4"),
        lambda: SegmentActivation(header=_H, part_index=2, kind="approach", t_plan_s=3.5),
        lambda: FsmState(
            header=_H,
            state="part:2",
            part_index=2,
            transition="part:1 -> part:2",
            reason="part end time reached",
        ),
        lambda: GroundTruth(
            header=_H,
            base_pose=Pose2D(x_m=1.0, y_m=-0.5, yaw_rad=0.3),
            joint_positions_rad=(0.15, -1.1),
            objects=(NamedPose(name="drill_tip", frame="world", pose=_POSE),),
            contacts=(Contact(body_a="bit", body_b="plate", force_n=1.5, point_m=(1.0, 0.0, 1.0)),),
        ),
        lambda: SampledFaults(
            header=_H,
            base_offset=Pose2D(x_m=0.03, y_m=-0.01, yaw_rad=0.02),
            tool_offset=_POSE,
            encoder_offsets_rad=(0.001, -0.002),
            details={"image_noise_std": 2.0},
        ),
        lambda: RootEstimate(
            header=_H,
            frame="base_link",
            pose=_POSE,
            linear_velocity_m_s=(0.01, 0.0, -0.002),
            angular_velocity_rad_s=(0.0, 0.003, 0.0),
        ),
        lambda: HumanoidTruth(
            header=_H,
            root_pose=_POSE,
            tilt_rad=0.002,
            com_m=(0.01, 0.0, 0.87),
            held_by="gripper_left_base_link",
            held_object="box",
            held_handle="left",
            T_gripper_object=_POSE,
        ),
        lambda: StepTrace(
            header=_H,
            now_ns=1_250_000_000,
            consumed=(MsgRef(key="sim/joint_state", seq=250),),
            produced=(MsgRef(key="controller/command", seq=250),),
        ),
        lambda: Fault(
            header=_H,
            component="vision",
            kind="rejected_message",
            key="sim/image",
            message="invalid message",
        ),
        lambda: Event(
            header=_H, kind="measurement_lost", message="no vision for 0.5 s", values={"age_s": 0.5}
        ),
        lambda: ComponentStats(
            header=_H,
            component="controller",
            steps=1000,
            keys=(KeyCounters(key="sim/joint_state", received=1000, decoded=1000),),
        ),
    )
}
