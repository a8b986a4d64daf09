"""A measured relative pose of the edge task, from the object poses of ONE image.

Vision publishes, per image, the poses of the objects it sees in the camera's optical frame
(``T_cam_<object>``, the object frame where the scenario places its tags). An edge task
controls the pose of a robot-side frame F in a target frame T (`T_target_frame`); both hang
on something whose pose in the camera is known from the same image:

    T_target_frame = T_A_target⁻¹ · T_cam_A⁻¹ · T_cam_B · T_B_frame

where A is a seen object carrying the target (with its nominal placement ``T_A_target``) and
B is either a seen object carrying the frame (``T_B_frame``) or, without tags on that side,
the robot frame itself, whose camera pose comes from the kinematic chain camera → frame at
the image's configuration (the head, torso and arm joints: no root, no localisation).

* Tiago's tool tip in a hole: A = the part (``T_part_hole``), B = the held tool
  (``T_tool_tip``), both seen — insensitive to how the tool sits in the hand too.
* Talos' gripper on a handle: A = the box (``T_box_handle``), B = the gripper's base link,
  seen by its tags (``T_link_grasp``); without tags on it, the grasp frame through the
  kinematics of the camera.
* Talos' held box on the table: A = the table (the surface frame), B = the box, both seen.

Both object poses come from one image, so the result does not depend on where the robot
believes its base is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from bus_schemas import ObjectPoses

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class SeenObjects:
    """Objects seen together in one image.

    Attributes:
        stamp_ns: The image's stamp (simulation time it was taken).
        poses: (object name, T_cam_object as 16 floats row-major, m), in the order asked for.
    """

    stamp_ns: int
    poses: tuple[tuple[str, tuple[float, ...]], ...]

    def T_cam(self, name: str) -> FloatArray:
        """T_cam_<name>, 4x4 (KeyError if the object is not in this image's entry)."""
        for object_name, T in self.poses:
            if object_name == name:
                return np.array(T).reshape(4, 4)
        raise KeyError(f"{name!r} not among the seen objects {[n for n, _ in self.poses]}")


def absorb_object_poses(
    previous: SeenObjects | None, poses: ObjectPoses, names: tuple[str, ...]
) -> SeenObjects | None:
    """The newest image where all of `names` are seen: `poses` if it has them, else `previous`.

    Args:
        previous: The last image with all these objects, or None.
        poses: A new vision result.
        names: Object names in the tag map (e.g. ``("drill", "part")``).

    Returns:
        The newer of the two (an older or same-stamped `poses` does not replace `previous`).
    """
    if previous is not None and poses.header.stamp_ns <= previous.stamp_ns:
        return previous
    found = {o.name: o.T_camera_object for o in poses.objects}
    if any(name not in found for name in names):
        return previous
    matrices = [found[name].matrix() for name in names]
    if not all(np.all(np.isfinite(T)) for T in matrices):
        return previous
    return SeenObjects(
        stamp_ns=poses.header.stamp_ns,
        poses=tuple((n, tuple(T.ravel().tolist())) for n, T in zip(names, matrices, strict=True)),
    )


def inverse_transform(T: FloatArray) -> FloatArray:
    """Inverse of a rigid transform, 4x4."""
    inv = np.eye(4)
    R = T[:3, :3]
    inv[:3, :3] = R.T
    inv[:3, 3] = -R.T @ T[:3, 3]
    return inv


@dataclass(frozen=True)
class RelativePoseMeasurement:
    """How one edge task's value is read off an image (see the module docstring).

    Attributes:
        target_object: A, the seen object carrying the target frame.
        T_object_target: ``T_A_target``, 4x4.
        frame_object: B, the seen object carrying the task's frame; None when the frame is
            the robot's own (its camera pose then comes from the kinematics).
        T_object_frame: ``T_B_frame``, 4x4 (unused when `frame_object` is None).
    """

    target_object: str
    T_object_target: FloatArray
    frame_object: str | None = None
    T_object_frame: FloatArray | None = None

    @property
    def objects(self) -> tuple[str, ...]:
        """The objects that must be seen in one image, in the order vision results keep."""
        if self.frame_object is None:
            return (self.target_object,)
        return (self.frame_object, self.target_object)

    def compute(self, seen: SeenObjects, T_cam_frame: FloatArray | None = None) -> FloatArray:
        """T_target_frame (4x4, m) measured in the image of `seen`.

        Args:
            seen: Object poses from one image (with this measurement's `objects`).
            T_cam_frame: The robot frame in the camera at the image's configuration, from
                the kinematic model (needed when `frame_object` is None).
        """
        # evaluated left to right, as Tiago's controller always has (same bits)
        T_target_cam = inverse_transform(self.T_object_target) @ inverse_transform(
            seen.T_cam(self.target_object)
        )
        if self.frame_object is None:
            if T_cam_frame is None:
                raise ValueError("a robot-side frame needs its camera pose (T_cam_frame)")
            return T_target_cam @ T_cam_frame
        assert self.T_object_frame is not None
        return T_target_cam @ seen.T_cam(self.frame_object) @ self.T_object_frame
