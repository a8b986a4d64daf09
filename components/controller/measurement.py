"""The measured relative pose of the tool tip w.r.t. a hole, from one image's object poses.

Vision publishes, per image, the poses of the objects it sees in the camera's optical frame:
``T_cam_tool`` (the tool's object frame, where the scenario places the tool's tags — the same
frame as the robot model's ``<tool>`` frame) and ``T_cam_part`` (the part frame, where the
part's tags and holes are placed). With the nominal tip-in-tool ``T_tool_tip`` and hole-in-part
``T_part_hole`` of the scenario, the pose of the tip in the hole frame is

    T_hole_tip = T_part_hole⁻¹ · T_cam_part⁻¹ · T_cam_tool · T_tool_tip

i.e. the inverse of T_tip_hole = T_tool_tip⁻¹ · T_cam_tool⁻¹ · T_cam_part · T_part_hole.
``T_hole_tip`` is what the controller's relative-pose task controls (`T_target_frame` with the
hole as target and the tip as frame). Both poses come from ONE image, so the result does not
depend on where the robot believes its base is, nor on how the tool sits in the hand (the
tool's tags are on the tool).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from bus_schemas import ObjectPoses

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class SeenObjects:
    """The tool and the part seen together in one image.

    Attributes:
        stamp_ns: The image's stamp (simulation time it was taken).
        T_cam_tool: Tool frame in the camera's optical frame, 16 floats row-major (m).
        T_cam_part: Part frame in the camera's optical frame, 16 floats row-major (m).
    """

    stamp_ns: int
    T_cam_tool: tuple[float, ...]
    T_cam_part: tuple[float, ...]


def absorb_object_poses(
    previous: SeenObjects | None, poses: ObjectPoses, tool: str, part: str
) -> SeenObjects | None:
    """The newest image where both objects are seen: `poses` if it has both, else `previous`.

    Args:
        previous: The last image with both objects, or None.
        poses: A new vision result.
        tool: Object name of the tool in the tag map (e.g. ``drill``).
        part: Object name of the part (e.g. ``part``).

    Returns:
        The newer of the two (an older or same-stamped `poses` does not replace `previous`).
    """
    if previous is not None and poses.header.stamp_ns <= previous.stamp_ns:
        return previous
    found = {o.name: o.T_camera_object for o in poses.objects}
    if tool not in found or part not in found:
        return previous
    T_tool, T_part = found[tool].matrix(), found[part].matrix()
    if not (np.all(np.isfinite(T_tool)) and np.all(np.isfinite(T_part))):
        return previous
    return SeenObjects(
        stamp_ns=poses.header.stamp_ns,
        T_cam_tool=tuple(T_tool.ravel().tolist()),
        T_cam_part=tuple(T_part.ravel().tolist()),
    )


def _inverse(T: FloatArray) -> FloatArray:
    inv = np.eye(4)
    R = T[:3, :3]
    inv[:3, :3] = R.T
    inv[:3, 3] = -R.T @ T[:3, 3]
    return inv


def compute_tip_in_hole(
    seen: SeenObjects, T_tool_tip: FloatArray, T_part_hole: FloatArray
) -> FloatArray:
    """T_hole_tip (4x4, m) measured in the image of `seen` (see the module docstring).

    Args:
        seen: Tool and part poses from one image.
        T_tool_tip: Nominal tool-tip frame in the tool frame (4x4).
        T_part_hole: Nominal hole frame in the part frame (4x4).
    """
    T_cam_tool = np.array(seen.T_cam_tool).reshape(4, 4)
    T_cam_part = np.array(seen.T_cam_part).reshape(4, 4)
    return _inverse(T_part_hole) @ _inverse(T_cam_part) @ T_cam_tool @ T_tool_tip
