"""The robot's visual meshes, logged once, and its moving bodies posed by forward kinematics.

Each moving joint of the model (the planar root, the torso, the arm, the head) gets one entity
``<root>/<child link>`` whose temporal transform is the joint's world pose; every visual
geometry rigidly attached to that joint is a static child, ``<root>/<child link>/<geometry>``,
placed in the joint frame. So a frame of the robot costs one transform per moving joint
(11 for Tiago), not one per link (40), and the meshes are sent once per robot.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin
import rerun as rr

from components.robot_model import RobotModel
from components.robot_model.paths import package_root


@dataclass(frozen=True)
class VisualPart:
    """One visual geometry: where it hangs and what it draws.

    Attributes:
        entity: Path relative to the robot root, ``<body>/<geometry name>``.
        joint_id: Pinocchio joint the geometry moves with.
        T_joint_geometry: Placement of the geometry in the joint frame, 4x4.
        archetype: The Rerun archetype drawing it, in the geometry frame.
    """

    entity: str
    joint_id: int
    T_joint_geometry: npt.NDArray[np.float64]
    archetype: rr.AsComponents


def vertex_normals(
    vertices: npt.NDArray[np.float64], triangles: npt.NDArray[np.int64]
) -> npt.NDArray[np.float32]:
    """Area-weighted vertex normals (unit; zero for unused vertices)."""
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    face = np.cross(b - a, c - a)
    normals = np.zeros_like(vertices)
    for i in range(3):
        np.add.at(normals, triangles[:, i], face)
    norm = np.linalg.norm(normals, axis=1, keepdims=True)
    return (normals / np.where(norm > 0, norm, 1.0)).astype(np.float32)


def _rgba(color: npt.ArrayLike, tint: tuple[int, int, int, int] | None) -> list[int]:
    rgba = [int(round(255 * min(1.0, max(0.0, float(x))))) for x in np.asarray(color)[:4]]
    if tint is None:
        return rgba
    return [(rgba[i] + tint[i]) // 2 for i in range(3)] + [tint[3]]


def _archetype(geometry: object, color: list[int]) -> rr.AsComponents | None:
    kind = type(geometry).__name__
    if kind.startswith("BVHModel"):
        vertices = np.asarray(geometry.vertices(), dtype=np.float64)  # type: ignore[attr-defined]
        n = geometry.num_tris  # type: ignore[attr-defined]
        tris = np.array([[t[0], t[1], t[2]] for t in map(geometry.tri_indices, range(n))])  # type: ignore[attr-defined]
        return rr.Mesh3D(
            vertex_positions=vertices.astype(np.float32),
            triangle_indices=tris.astype(np.uint32),
            vertex_normals=vertex_normals(vertices, tris),
            albedo_factor=color,
        )
    if kind == "Box":
        return rr.Boxes3D(half_sizes=[geometry.halfSide], colors=[color], fill_mode="solid")  # type: ignore[attr-defined]
    if kind == "Cylinder":
        return rr.Cylinders3D(
            lengths=[2 * geometry.halfLength],  # type: ignore[attr-defined]
            radii=[geometry.radius],  # type: ignore[attr-defined]
            colors=[color],
            fill_mode="solid",
        )
    if kind == "Sphere":
        r = geometry.radius  # type: ignore[attr-defined]
        return rr.Ellipsoids3D(half_sizes=[[r, r, r]], colors=[color], fill_mode="solid")
    return None


def body_names(model: pin.Model) -> dict[int, str]:
    """Joint id -> name of its child link (the first body frame it carries)."""
    names: dict[int, str] = {}
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint not in names:
            names[frame.parentJoint] = frame.name
    return names


def load_visual_parts(
    robot: RobotModel, tint: tuple[int, int, int, int] | None = None
) -> tuple[VisualPart, ...]:
    """Every visual geometry of the robot's URDF (meshes loaded once, by pinocchio/coal).

    Args:
        robot: The shared robot model (its sanitised URDF has absolute mesh paths).
        tint: RGBA blended into every colour (RGB averaged, alpha replaced), or None.
    """
    visual = pin.buildGeomFromUrdfString(
        robot.model, robot.urdf_text, pin.GeometryType.VISUAL, package_dirs=[str(package_root())]
    )
    bodies = body_names(robot.model)
    parts = []
    for geom in visual.geometryObjects:
        archetype = _archetype(geom.geometry, _rgba(geom.meshColor, tint))
        if archetype is None or geom.parentJoint == 0:
            continue
        entity = f"{bodies[geom.parentJoint]}/{geom.name}"
        parts.append(VisualPart(entity, int(geom.parentJoint), geom.placement.homogeneous, archetype))
    return tuple(parts)


class RobotPoser:
    """Forward kinematics of the moving bodies and of named frames, for one robot model."""

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self._data = robot.model.createData()
        self.bodies = body_names(robot.model)

    def set_configuration(self, q: npt.NDArray[np.float64]) -> None:
        """Run forward kinematics at configuration q (nq,)."""
        pin.forwardKinematics(self.robot.model, self._data, q)

    def body_poses(self) -> Iterator[tuple[str, npt.NDArray[np.float64]]]:
        """(child link name, T_world_joint 4x4) of every moving joint, after `set_configuration`."""
        for joint_id, name in self.bodies.items():
            if joint_id > 0:
                yield name, self._data.oMi[joint_id].homogeneous

    def frame_pose(self, frame: str) -> npt.NDArray[np.float64]:
        """T_world_frame (4x4) after `set_configuration`. Raises UnknownFrame."""
        fid = self.robot.frame_id(frame)
        return pin.updateFramePlacement(self.robot.model, self._data, fid).homogeneous


def log_robot_meshes(stream: rr.RecordingStream, root: str, parts: tuple[VisualPart, ...]) -> None:
    """Static: each visual geometry under ``root`` with its placement in its joint frame."""
    for part in parts:
        entity = f"{root}/{part.entity}"
        T = part.T_joint_geometry
        stream.log(
            entity, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), static=True
        )
        stream.log(entity, part.archetype, static=True)
