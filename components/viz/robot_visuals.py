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
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin
import rerun as rr

from components.robot_model import RobotModel
from components.robot_model.paths import package_root


@dataclass(frozen=True, eq=False)
class VisualPart:
    """One visual geometry: where it hangs and what it draws (loaded once, drawn per robot).

    Attributes:
        entity: Path relative to the robot root, ``<body>/<geometry name>``.
        joint_id: Pinocchio joint the geometry moves with.
        T_joint_geometry: Placement of the geometry in the joint frame, 4x4.
        kind: ``mesh``, ``box``, ``cylinder`` or ``sphere``.
        arrays: mesh: vertices (n, 3), triangles (m, 3), normals (n, 3); box: half sizes;
            cylinder: (radius, half length); sphere: (radius,). In metres.
        color: RGBA from the URDF material, 0..255.
    """

    entity: str
    joint_id: int
    T_joint_geometry: npt.NDArray[np.float64]
    kind: str
    arrays: tuple[npt.NDArray[np.float64], ...]
    color: tuple[int, ...]

    def archetype(self, tint: tuple[int, int, int, int] | None = None) -> rr.AsComponents:
        """The Rerun archetype drawing the geometry in its frame, optionally tinted."""
        c = list(self.color)
        if tint is not None:
            c = [(c[i] + tint[i]) // 2 for i in range(3)] + [tint[3]]
        a = self.arrays
        if self.kind == "mesh":
            return rr.Mesh3D(vertex_positions=a[0], triangle_indices=a[1], vertex_normals=a[2],
                             albedo_factor=c)  # fmt: skip
        if self.kind == "box":
            return rr.Boxes3D(half_sizes=[a[0]], colors=[c], fill_mode="solid")
        if self.kind == "cylinder":
            radius, half_length = a[0]
            return rr.Cylinders3D(lengths=[2 * half_length], radii=[radius], colors=[c],
                                  fill_mode="solid")  # fmt: skip
        r = float(a[0][0])
        return rr.Ellipsoids3D(half_sizes=[[r, r, r]], colors=[c], fill_mode="solid")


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


def _rgba(color: npt.ArrayLike) -> tuple[int, ...]:
    return tuple(round(255 * min(1.0, max(0.0, float(x)))) for x in np.asarray(color)[:4])


def _shape(geometry: object) -> tuple[str, tuple[npt.NDArray[Any], ...]] | None:
    # mesh arrays are float32 vertices, uint32 triangles and float32 normals; others float64
    kind = type(geometry).__name__
    g: Any = geometry
    if kind.startswith("BVHModel"):
        vertices = np.asarray(g.vertices(), dtype=np.float64)
        tris = np.array([[t[0], t[1], t[2]] for t in map(g.tri_indices, range(g.num_tris))])
        normals = vertex_normals(vertices, tris)
        return "mesh", (vertices.astype(np.float32), tris.astype(np.uint32), normals)
    if kind == "Box":
        return "box", (np.asarray(g.halfSide, dtype=np.float64),)
    if kind == "Cylinder":
        return "cylinder", (np.array([g.radius, g.halfLength]),)
    if kind == "Sphere":
        return "sphere", (np.array([g.radius]),)
    return None


def body_names(model: pin.Model) -> dict[int, str]:
    """Joint id -> name of its child link (the first body frame it carries)."""
    names: dict[int, str] = {}
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint not in names:
            names[frame.parentJoint] = frame.name
    return names


_LOADED: dict[str, tuple[VisualPart, ...]] = {}


def load_visual_parts(robot: RobotModel) -> tuple[VisualPart, ...]:
    """Every visual geometry of the robot's URDF, loaded by pinocchio/coal (the sanitised
    URDF of the shared robot model has absolute mesh paths); cached per URDF text."""
    cached = _LOADED.get(robot.urdf_text)
    if cached is not None:
        return cached
    visual = pin.buildGeomFromUrdfString(
        robot.model, robot.urdf_text, pin.GeometryType.VISUAL, package_dirs=[str(package_root())]
    )
    bodies = body_names(robot.model)
    parts = []
    for geom in visual.geometryObjects:
        shape = _shape(geom.geometry)
        if shape is None or geom.parentJoint == 0:
            continue
        entity = f"{bodies[geom.parentJoint]}/{geom.name}"
        T = geom.placement.homogeneous
        parts.append(VisualPart(entity, geom.parentJoint, T, *shape, _rgba(geom.meshColor)))
    _LOADED[robot.urdf_text] = tuple(parts)
    return _LOADED[robot.urdf_text]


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


def log_robot_meshes(
    stream: rr.RecordingStream,
    root: str,
    parts: tuple[VisualPart, ...],
    tint: tuple[int, int, int, int] | None = None,
) -> None:
    """Static: each visual geometry under ``root`` with its placement in its joint frame."""
    for part in parts:
        entity = f"{root}/{part.entity}"
        T = part.T_joint_geometry
        stream.log(entity, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), static=True)
        stream.log(entity, part.archetype(tint), static=True)
