"""What a robot is for this project: a URDF, a base kind, actuated joints and extra frames."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

BaseKind = Literal["planar", "free_flyer", "fixed"]


@dataclass(frozen=True)
class ExtraFrame:
    """A frame added to the model, rigidly attached to an existing frame.

    Attributes:
        name: New frame name (e.g. ``drill_tip``).
        parent_frame: Existing frame it is attached to (e.g. ``arm_tool_link``).
        T_parent_frame: Pose of the new frame in the parent frame, 4x4 homogeneous.
    """

    name: str
    parent_frame: str
    T_parent_frame: tuple[tuple[float, ...], ...] = tuple(tuple(r) for r in np.eye(4))

    def matrix(self) -> npt.NDArray[np.float64]:
        return np.array(self.T_parent_frame, dtype=np.float64)  # (4, 4)


@dataclass(frozen=True)
class RobotSpec:
    """Everything needed to build the same robot in the planner, controller and simulator.

    Attributes:
        name: Robot name, e.g. ``tiago``.
        urdf: Path of the URDF inside example-robot-data's ``robots/`` folder.
        base: ``planar`` (mobile base: x, y, yaw), ``free_flyer`` (humanoid) or ``fixed``.
        actuated_joints: Joints that are commanded, in command order.
        fixed_joints: Joints turned fixed at load time (wheels, fingers of a rigid grip).
        extra_frames: Frames added on links (tool tip, tags, grippers).
        camera_frame: The head camera's optical frame (x right, y down, z forward).
        srdf: Optional SRDF inside ``robots/`` (disabled collision pairs, reference postures).
    """

    name: str
    urdf: str
    base: BaseKind
    actuated_joints: tuple[str, ...]
    fixed_joints: tuple[str, ...] = ()
    extra_frames: tuple[ExtraFrame, ...] = field(default=())
    camera_frame: str = ""
    srdf: str | None = None


TIAGO_ARM = tuple(f"arm_{i}_joint" for i in range(1, 8))
TIAGO_HAND = (
    "hand_thumb_joint",
    "hand_index_joint",
    "hand_mrl_joint",
    *(
        f"hand_{finger}_{part}_joint"
        for finger in ("thumb", "index", "middle", "ring", "little")
        for part in (
            "abd",
            "virtual_1",
            "flex_1",
            "virtual_2",
            "flex_2",
            "virtual_3",
            "flex_3",
        )
    ),
)


def tiago_spec(extra_frames: tuple[ExtraFrame, ...] = ()) -> RobotSpec:
    """Tiago with its hey5 hand made rigid: planar base + torso + 7 arm + 2 head joints."""
    return RobotSpec(
        name="tiago",
        urdf="tiago_description/robots/tiago.urdf",
        base="planar",
        actuated_joints=("torso_lift_joint", *TIAGO_ARM, "head_1_joint", "head_2_joint"),
        fixed_joints=("wheel_right_joint", "wheel_left_joint", *TIAGO_HAND),
        extra_frames=extra_frames,
        camera_frame="xtion_rgb_optical_frame",
    )


TALOS_LEGS = tuple(f"leg_{side}_{i}_joint" for side in ("left", "right") for i in range(1, 7))
TALOS_TORSO = ("torso_1_joint", "torso_2_joint")
TALOS_HEAD = ("head_1_joint", "head_2_joint")
TALOS_ARMS = tuple(
    joint
    for side in ("left", "right")
    for joint in (*(f"arm_{side}_{i}_joint" for i in range(1, 8)), f"gripper_{side}_joint")
)


def talos_spec(extra_frames: tuple[ExtraFrame, ...] = ()) -> RobotSpec:
    """Talos (`talos_reduced`): free-floating root, 32 actuated joints in the URDF's order,
    with a grasp frame per gripper (``gripper_<side>_grasp``, `talos_grasp.py`).

    The fingers of `talos_reduced` are fixed joints already (their `<mimic>` tags are stripped
    by the sanitiser); the gripper joints are actuated but a grasp is a rigid attachment.
    """
    from components.robot_model.talos_grasp import talos_grasp_frames  # needs ExtraFrame

    return RobotSpec(
        name="talos",
        urdf="talos_data/robots/talos_reduced.urdf",
        base="free_flyer",
        actuated_joints=(*TALOS_LEGS, *TALOS_TORSO, *TALOS_ARMS, *TALOS_HEAD),
        extra_frames=(*talos_grasp_frames(), *extra_frames),
        camera_frame="rgbd_rgb_optical_frame",
        srdf="talos_data/srdf/talos.srdf",
    )


# The robots a scenario may name (`[robot] model = ...`).
ROBOT_SPECS = {"tiago": tiago_spec, "talos": talos_spec}
