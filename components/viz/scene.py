"""The scenario's objects, drawn in their own frames: logged once, statically.

An object's pose is a temporal transform on ``world/objects/<name>`` (nominal from the
scenario at the first logged time, then ground truth); its shapes are static children. The
static obstacles (stand, table) are static with their pose.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import rerun as rr

from components.scenario import Scenario, homogeneous
from components.scenario.objects import Box, Part, Tool

OBJECTS = "world/objects"
TAG_COLOR = (20, 20, 20, 255)
HOLE_COLOR = (220, 30, 30, 255)
BIT_COLOR = (200, 200, 210, 255)


def _rgba(rgb: tuple[float, float, float]) -> tuple[int, int, int, int]:
    r, g, b = (round(255 * c) for c in rgb)
    return (r, g, b, 255)


def _log_placed(
    stream: rr.RecordingStream, entity: str, T: npt.NDArray[np.float64], shape: rr.AsComponents
) -> None:
    stream.log(entity, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), static=True)
    stream.log(entity, shape, static=True)


def _box(box: Box) -> rr.Boxes3D:
    return rr.Boxes3D(
        half_sizes=[np.asarray(box.size_m) / 2], colors=[_rgba(box.color_rgb)], fill_mode="solid"
    )


def circle(radius_m: float, n: int = 24) -> npt.NDArray[np.float64]:
    """A closed circle in the xy plane, (n + 1, 3)."""
    a = np.linspace(0.0, 2 * np.pi, n + 1)
    return np.column_stack([radius_m * np.cos(a), radius_m * np.sin(a), np.zeros_like(a)])


def log_part(stream: rr.RecordingStream, part: Part) -> None:
    """The plate, its holes (entry circle and axis) and its tags, in the part frame."""
    root = f"{OBJECTS}/{part.name}"
    plate = homogeneous(np.eye(3), (0.0, 0.0, -part.thickness_m / 2))
    size = (part.width_m, part.height_m, part.thickness_m)
    shape = rr.Boxes3D(
        half_sizes=[np.asarray(size) / 2], colors=[_rgba(part.color_rgb)], fill_mode="solid"
    )
    _log_placed(stream, f"{root}/plate", plate, shape)
    for hole in part.holes:
        ring = circle(hole.diameter_m / 2) + np.array([0.0, 0.0, -0.001])  # in front of the face
        axis = np.array([[0.0, 0.0, -0.05], [0.0, 0.0, hole.depth_m]])
        shape = rr.LineStrips3D(
            [ring, axis], colors=[HOLE_COLOR], radii=[0.0008], labels=[hole.name, ""]
        )
        _log_placed(stream, f"{root}/holes/{hole.name}", hole.T_part_hole(), shape)
    for tag in part.tags:
        _log_tag(stream, f"{root}/tags/{tag.id}", tag.pose.matrix(), tag.size_m, tag.id)


def _log_tag(
    stream: rr.RecordingStream, entity: str, T: npt.NDArray[np.float64], size_m: float, tag_id: int
) -> None:
    shape = rr.Boxes3D(
        half_sizes=[[size_m / 2, size_m / 2, 0.0005]],
        colors=[TAG_COLOR],
        fill_mode="solid",
        labels=[f"tag {tag_id}"],
        show_labels=False,
    )
    _log_placed(stream, entity, T, shape)


def log_tool(stream: rr.RecordingStream, tool: Tool, root: str) -> None:
    """The drill's boxes, bit and tags in the tool frame, under ``root``."""
    for box in tool.boxes:
        _log_placed(stream, f"{root}/{box.name}", box.pose.matrix(), _box(box))
    bit = tool.bit
    T_bit = bit.pose.matrix() @ homogeneous(np.eye(3), (0.0, 0.0, bit.length_m / 2))
    shape = rr.Cylinders3D(
        lengths=[bit.length_m], radii=[bit.diameter_m / 2], colors=[BIT_COLOR], fill_mode="solid"
    )
    _log_placed(stream, f"{root}/bit", T_bit, shape)
    for tag in tool.tags:
        _log_tag(stream, f"{root}/tags/{tag.id}", tag.pose.matrix(), tag.size_m, tag.id)


def log_static_scene(stream: rr.RecordingStream, scenario: Scenario) -> None:
    """Everything of the scenario that is drawn in an object frame, once."""
    stream.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for obstacle in scenario.obstacles:
        shape = rr.Boxes3D(
            half_sizes=[np.asarray(obstacle.size_m) / 2],
            colors=[_rgba(obstacle.color_rgb)],
            fill_mode="solid",
        )
        _log_placed(stream, f"{OBJECTS}/{obstacle.name}", obstacle.pose.matrix(), shape)
    log_part(stream, scenario.part)
    log_tool(stream, scenario.tool, f"{OBJECTS}/{scenario.tool.name}")
