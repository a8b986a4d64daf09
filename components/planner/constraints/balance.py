"""Quasi-static balance of a humanoid: both soles fixed, centre of mass over the support polygon.

The paper's system-level task for Talos: every planned configuration keeps both soles where
they are on the floor and the centre of mass (CoM) projected inside the support polygon, the
convex hull of the two soles' contact rectangles. The projector satisfies equalities, so the
CoM is held at the polygon's centroid (a margin of about 10 cm for Talos at `half_sitting`);
`support_margin` measures how far inside it actually is.

The sole rectangles come from the collision meshes of the ankle links (``leg_*_6_link``, the
foot): the mesh vertices within `SOLE_BAND_M` of its lowest point, in the sole frame. For
`talos_reduced` this gives x ∈ [-0.111, 0.100] m and y ∈ [-0.062, 0.062] m, slightly inside
the mesh's bounding box (the sole's rounded edges do not carry load).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.constraints.constraint_set import Constraint, Residual
from components.planner.constraints.relative_pose import RelativePoseConstraint
from components.robot_model import RobotModel, RobotModelError

TALOS_SOLES = ("left_sole_link", "right_sole_link")
SOLE_BAND_M = 0.005  # vertices this close to the mesh bottom form the contact footprint
WORLD_FRAME = 0  # pinocchio's "universe" frame: identity placement, zero Jacobian


def fixed_frame_constraint(name: str, frame: int, T_world_frame: pin.SE3) -> RelativePoseConstraint:
    """Frame `frame` held at `T_world_frame` (6-D): a sole that must not move.

    The error is the one of `RelativePoseConstraint` with the world as reference frame:
    translation and ``log3`` of ``T_world_frame⁻¹ · T_world_frame(q)`` (m, rad), with its
    Jacobian in the form the projector expects.
    """
    T = tuple(tuple(float(x) for x in row) for row in T_world_frame.homogeneous)
    return RelativePoseConstraint(name, WORLD_FRAME, frame, T)


@dataclass(frozen=True)
class CenterOfMassConstraint:
    """Horizontal position of the centre of mass at `target_xy` (2-D, metres).

    The CoM is the one of the subtree of `root_joint` (the robot's free-flyer, joint 1), so
    objects added to the model later as free-flyers of their own do not count.

    Attributes:
        name: Readable name.
        target_xy: World x, y of the CoM, in metres.
        root_joint: Joint whose subtree's CoM is constrained.
    """

    name: str
    target_xy: tuple[float, float]
    root_joint: int = 1

    def compute(self, model: pin.Model, data: pin.Data) -> Residual:
        """Residual (2,) and Jacobian (2, nv), from the kinematics already in `data`."""
        J = pin.jacobianSubtreeCenterOfMass(model, data, self.root_joint)  # (3, nv), world
        com = data.com[self.root_joint]  # world position after the call above
        return Residual(com[:2] - np.array(self.target_xy), J[:2].copy())


@dataclass(frozen=True)
class SoleContact:
    """Contact rectangle of a sole, in the sole frame (z = 0 is the sole plane).

    Attributes:
        frame: Sole frame name.
        x_range_m: (min, max) along the sole frame's x (forward), in metres.
        y_range_m: (min, max) along its y (left), in metres.
    """

    frame: str
    x_range_m: tuple[float, float]
    y_range_m: tuple[float, float]

    def corners(self) -> npt.NDArray[np.float64]:
        """(4, 3) corners in the sole frame."""
        (x0, x1), (y0, y1) = self.x_range_m, self.y_range_m
        return np.array([[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]])


def sole_contact(robot: RobotModel, frame: str, band_m: float = SOLE_BAND_M) -> SoleContact:
    """The contact rectangle of sole `frame`, from the collision meshes of its link.

    Raises:
        RobotModelError: If no collision mesh moves with the sole frame.
    """
    model, geom = robot.model, robot.collision_model
    sole = model.frames[robot.frame_id(frame)]
    points = []
    for obj in geom.geometryObjects:
        if obj.parentJoint != sole.parentJoint or not hasattr(obj.geometry, "vertices"):
            continue
        v = np.asarray(obj.geometry.vertices(), dtype=np.float64)  # (k, 3) in the object frame
        T_sole_obj = sole.placement.actInv(obj.placement)
        points.append(v @ T_sole_obj.rotation.T + T_sole_obj.translation)
    if not points:
        raise RobotModelError(f"no collision mesh moves with sole frame {frame!r}")
    p = np.vstack(points)
    foot = p[p[:, 2] < p[:, 2].min() + band_m]
    lo, hi = foot[:, :2].min(axis=0), foot[:, :2].max(axis=0)
    return SoleContact(frame, (float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1])))


def sole_contacts(
    robot: RobotModel, frames: Sequence[str] = TALOS_SOLES
) -> tuple[SoleContact, ...]:
    """The contact rectangles of the robot's soles (Talos's two by default)."""
    return tuple(sole_contact(robot, f) for f in frames)


def convex_hull(points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """(k, 2) vertices of the convex hull of (n, 2) points, counter-clockwise (monotone chain)."""
    pts = sorted({(float(x), float(y)) for x, y in points})

    def half(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2 and _cross(out[-2], out[-1], p) <= 0.0:
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(half(pts) + half(pts[::-1]))


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def polygon_centroid(polygon: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """(2,) area centroid of a counter-clockwise polygon (k, 2)."""
    x, y = polygon[:, 0], polygon[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2.0
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6.0 * area)


def signed_distance(point: npt.ArrayLike, polygon: npt.NDArray[np.float64]) -> float:
    """Distance (m) from `point` (2,) to the boundary of a convex CCW polygon, positive inside."""
    p = np.asarray(point, dtype=np.float64)
    a, b = polygon, np.roll(polygon, -1, axis=0)
    edge = b - a  # (k, 2)
    length = np.linalg.norm(edge, axis=1)
    outward = np.stack([edge[:, 1], -edge[:, 0]], axis=1) / length[:, None]
    beyond = np.einsum("ij,ij->i", p - a, outward)  # > 0 outside the edge's line
    if beyond.max() <= 0.0:
        return float(-beyond.max())
    t = np.clip(np.einsum("ij,ij->i", p - a, edge) / length**2, 0.0, 1.0)
    nearest = a + t[:, None] * edge
    return -float(np.linalg.norm(p - nearest, axis=1).min())


def support_polygon(
    model: pin.Model, data: pin.Data, contacts: Sequence[SoleContact]
) -> npt.NDArray[np.float64]:
    """(k, 2) world support polygon from the frame placements in `data`."""
    corners = []
    for contact in contacts:
        T = data.oMf[model.getFrameId(contact.frame)]
        corners.append(contact.corners() @ T.rotation.T + T.translation)
    return convex_hull(np.vstack(corners)[:, :2])


def support_margin(
    robot: RobotModel, q: npt.NDArray[np.float64], contacts: Sequence[SoleContact] | None = None
) -> float:
    """Signed distance (m) of the CoM's ground projection to the support polygon's boundary.

    Positive inside. The polygon is the convex hull of the soles' rectangles projected on the
    ground, so it is meaningful while the soles are flat on the floor.

    Args:
        robot: The robot (its own model: q is the robot's configuration).
        q: (nq,) configuration.
        contacts: Sole rectangles; by default derived from the collision meshes.
    """
    contacts = sole_contacts(robot) if contacts is None else contacts
    model = robot.model
    data = model.createData()
    com = pin.centerOfMass(model, data, q)  # also runs the forward kinematics
    pin.updateFramePlacements(model, data)
    return signed_distance(com[:2], support_polygon(model, data, contacts))


def quasi_static_balance_constraints(
    robot: RobotModel,
    q_ref: npt.NDArray[np.float64],
    contacts: Sequence[SoleContact] | None = None,
) -> tuple[Constraint, ...]:
    """Soles fixed at their pose in `q_ref` and CoM xy at the centroid of their support polygon.

    Frame and joint ids are the robot model's: the constraints also apply to a copy of it
    with frames or object joints added after the robot's (as the planner builds its model).

    Returns:
        One 6-D constraint per sole, then the 2-D CoM constraint (14 equations for Talos).
    """
    contacts = sole_contacts(robot) if contacts is None else contacts
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q_ref)
    soles = tuple(
        fixed_frame_constraint(
            f"fixed {c.frame}", robot.frame_id(c.frame), data.oMf[robot.frame_id(c.frame)]
        )
        for c in contacts
    )
    centre = polygon_centroid(support_polygon(model, data, contacts))
    com = CenterOfMassConstraint("com over support polygon", (float(centre[0]), float(centre[1])))
    return (*soles, com)
