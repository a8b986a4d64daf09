"""Grasping as a rigid attachment of an object to a robot link (any robot), and its release.

A grasp welds the object to the gripper's link at their relative pose of the moment (the
offset the physics gives, DESIGN §9), with PhysX D6 joints whose axes are locked. SAPIEN's
D6 (`PhysxDriveComponent`) starts with every axis free; in SAPIEN 3.0.3 only its linear axes
can be *locked* from Python (`set_limit_x(0, 0)`): `set_limit_cone`/`set_limit_pyramid` set
limit values but leave the swing axes free (measured: a 1 kg box hung off-centre swung
34° in 2 s). So the weld is three D6 joints, each locking the three linear axes at one of
three non-collinear points of the object: a body with three fixed points cannot move
(measured sag of a 1 kg box hung 0.2 m off its anchor: 8 µm).

While held, the object's shapes take `groups.HELD_GROUPS`: like Tiago's drill, a held object touches
the world, free objects and the floor, not the robot holding it (the closed fingers overlap its
handle and would push it against the weld). Release restores its own groups.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np
import numpy.typing as npt
import sapien

from sim import groups
from sim.errors import SimError
from sim.poses import from_sapien, to_sapien

ANCHOR_SPREAD_M: Final = 0.1  # distance of the 2nd and 3rd weld points from the 1st


@dataclass
class Attachment:
    """A held object: the weld joints and what release must restore.

    Attributes:
        obj: The held object's entity.
        link: The body it is welded to (an articulation link or a rigid body).
        T_link_object: Relative pose at attachment time, 4x4.
        joints: The weld's D6 joints (components of `obj`).
        saved_groups: The object's shapes' own collision groups.
        anchors: The weld points in the object frame, 4x4 each (one per joint).
    """

    obj: sapien.Entity
    link: sapien.physx.PhysxRigidBaseComponent
    T_link_object: npt.NDArray[np.float64]
    joints: list[sapien.physx.PhysxDriveComponent]
    saved_groups: list[list[int]]
    anchors: list[npt.NDArray[np.float64]]

    def slide(self, delta_link_m: npt.ArrayLike) -> None:
        """Move the held object by `delta_link_m` (link frame, m) in the grip: the weld's
        anchors on the link move, so PhysX pulls the object there on the next steps (a slow
        slip; a step of many millimetres would be a jolt)."""
        self.T_link_object = self.T_link_object.copy()
        self.T_link_object[:3, 3] += np.asarray(delta_link_m, dtype=np.float64)
        for joint, T_obj_anchor in zip(self.joints, self.anchors, strict=True):
            joint.set_pose_in_parent(to_sapien(self.T_link_object @ T_obj_anchor))

    def relative_pose(self) -> npt.NDArray[np.float64]:
        """The object's current pose in the link frame, 4x4 (stays `T_link_object` while held)."""
        return np.linalg.inv(from_sapien(self.link.entity_pose)) @ from_sapien(self.obj.pose)


def _body(obj: sapien.Entity) -> sapien.physx.PhysxRigidDynamicComponent:
    body = obj.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
    if not isinstance(body, sapien.physx.PhysxRigidDynamicComponent):  # None when missing
        raise SimError(f"object {obj.name!r} has no dynamic rigid body to attach")
    return body


def attach(
    obj: sapien.Entity,
    link: sapien.physx.PhysxRigidBaseComponent,
    held_groups: list[int] | None = None,
) -> Attachment:
    """Weld `obj` to `link` where it is now.

    Args:
        obj: An entity with a dynamic rigid body (a box, a drill).
        link: The gripper's link (`Humanoid.links[...]`, `SimRobot.links[...]`) or any body.
        held_groups: Collision groups of the object while held (default `groups.HELD_GROUPS`).

    Returns:
        The attachment, to pass to `detach`.
    """
    body = _body(obj)
    T_link = from_sapien(link.entity_pose)
    T_obj = from_sapien(obj.pose)
    T_link_obj = np.linalg.inv(T_link) @ T_obj
    centre = from_sapien(body.cmass_local_pose)[:3, 3]
    joints, anchors = [], []
    for offset in (np.zeros(3), ANCHOR_SPREAD_M * np.eye(3)[0], ANCHOR_SPREAD_M * np.eye(3)[1]):
        T_obj_anchor = np.eye(4)
        T_obj_anchor[:3, 3] = centre + offset
        anchors.append(T_obj_anchor)
        joint = sapien.physx.PhysxDriveComponent(body)
        joint.set_parent(link)
        joint.set_pose_in_parent(to_sapien(T_link_obj @ T_obj_anchor))
        joint.set_pose_in_child(to_sapien(T_obj_anchor))
        for lock in (joint.set_limit_x, joint.set_limit_y, joint.set_limit_z):
            lock(0.0, 0.0)
        obj.add_component(joint)
        joints.append(joint)
    saved = [list(shape.get_collision_groups()) for shape in body.collision_shapes]
    for shape in body.collision_shapes:
        shape.set_collision_groups(list(held_groups or groups.HELD_GROUPS))
    return Attachment(obj, link, T_link_obj, joints, saved, anchors)


def detach(attachment: Attachment) -> None:
    """Release the object: remove the weld, give back its collision groups."""
    for joint in attachment.joints:
        attachment.obj.remove_component(joint)
    attachment.joints.clear()
    for shape, saved in zip(
        _body(attachment.obj).collision_shapes, attachment.saved_groups, strict=True
    ):
        shape.set_collision_groups(saved)


def grasp_error(T_gripper: npt.ArrayLike, T_handle: npt.ArrayLike) -> tuple[float, float]:
    """(distance m, angle rad) between a gripper frame and a handle frame (world, 4x4 each).

    The distance is between the frames' origins; the angle is that of the rotation taking
    one frame to the other (the geodesic distance on SO(3), in [0, π]).
    """
    Tg, Th = np.asarray(T_gripper, dtype=np.float64), np.asarray(T_handle, dtype=np.float64)
    distance = float(np.linalg.norm(Tg[:3, 3] - Th[:3, 3]))
    cos = (np.trace(Tg[:3, :3].T @ Th[:3, :3]) - 1.0) / 2.0
    return distance, float(np.arccos(np.clip(cos, -1.0, 1.0)))


def within_grasp_tolerance(
    T_gripper: npt.ArrayLike,
    T_handle: npt.ArrayLike,
    max_dist_m: float,
    max_angle_rad: float,
) -> bool:
    """Whether a gripper that closes now grasps the handle (then: `attach` where it is).

    The rule: the planner's grasp puts the gripper frame on the handle frame (HPP's
    convention); a closing gripper takes the handle when its frame is within `max_dist_m` of
    the handle's origin AND within `max_angle_rad` of its orientation (both inclusive). Inside
    the tolerance, the residual offset is kept as the grasp offset: the weld is made at the
    current relative pose, not snapped onto the handle.
    """
    distance, angle = grasp_error(T_gripper, T_handle)
    return distance <= max_dist_m and angle <= max_angle_rad
