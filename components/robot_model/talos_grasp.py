"""Grasp frames of Talos's two grippers (`talos_reduced` has none of its own).

A grasp puts the gripper's grasp frame on the handle frame (HPP's convention, and the rule
the simulator's `close_gripper` applies), so the frame fixes where the hand is when it
holds. In the frame of ``gripper_<side>_base_link`` the fingers of `talos_reduced` point
along -z: their collision meshes span z ∈ [-0.152, -0.091] m at the tips, the double finger
at y ∈ [0.046, 0.071] m and the single one at y ∈ [-0.071, -0.046] m. The grasp frame is

* at ``(0, 0, -GRASP_DEPTH_M)``: centred between the fingers, 3 mm past the fingertips'
  ends, so that a hand on a handle of a face (z into the object) rests its fingertips
  against the face without entering it;
* z along the fingers (``-z`` of the base link: the approach direction, into the object),
  x along the fingers' opening (``-y`` of the base link, from the double to the single
  finger), y = z × x (``-x`` of the base link).

With this frame both hands reach the side handles of the box-flip box at its start pose in
balance, with the fingers spread horizontally (checked by the box-flip planner's tests).
The simulator closes a gripper on the handle nearest to this frame.
"""

from __future__ import annotations

import numpy as np

from components.robot_model.robot_spec import ExtraFrame

GRASP_DEPTH_M = 0.155  # base link origin -> grasp frame, along the fingers
TALOS_GRIPPERS = ("left", "right")

# columns: grasp x, y, z in the base link frame
_R_BASE_GRASP = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def grasp_frame_name(side: str) -> str:
    """Name of the grasp frame of gripper `side` (``left`` or ``right``)."""
    return f"gripper_{side}_grasp"


def hand_link_prefix(side: str) -> str:
    """Prefix of the collision shapes of the hand of `side` (the base link and fingers)."""
    return f"gripper_{side}_"


def talos_grasp_frames() -> tuple[ExtraFrame, ...]:
    """The two grasp frames, as extra frames of the robot spec (left, then right)."""
    T = np.eye(4)
    T[:3, :3] = _R_BASE_GRASP
    T[2, 3] = -GRASP_DEPTH_M
    rows = tuple(tuple(float(x) for x in row) for row in T)
    return tuple(
        ExtraFrame(grasp_frame_name(side), f"gripper_{side}_base_link", rows)
        for side in TALOS_GRIPPERS
    )
