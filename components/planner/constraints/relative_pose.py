"""Relative pose of two frames with masked components: grasp, pre-grasp, placement, leaf."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.constraints.constraint_set import Residual

RotationMode = Literal["full", "axis", "none"]
_EZ = np.array([0.0, 0.0, 1.0])


def _skew(w: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


@dataclass(frozen=True)
class RelativePoseConstraint:
    """Pose of frame `frame_b` in frame `frame_a` equal to `T_a_b` on selected components.

    With ``T_err = T_a_b⁻¹ · T_a_b(q)`` (so the error is expressed in the target frame):

    * position: the components of ``translation(T_err)`` selected by `position_mask` (m),
    * rotation ``"full"``: the components of ``log3(R_err)`` selected by `rotation_mask` (rad),
    * rotation ``"axis"``: x, y of ``R_err · z``: the z axes of target and frame b aligned,
      rotation about z free (a symmetric handle, an object standing on a surface),
    * rotation ``"none"``: no rotation component.

    Attributes:
        name: Readable name.
        frame_a: Reference frame id (handle, contact surface); may be a world-fixed frame.
        frame_b: Constrained frame id (gripper, object contact frame).
        T_a_b: Target pose of b in a, 4x4.
        position_mask: Which of x, y, z of the translation error are constrained.
        rotation: Rotation mode, see above.
        rotation_mask: Which log3 components are constrained in ``"full"`` mode.
    """

    name: str
    frame_a: int
    frame_b: int
    T_a_b: tuple[tuple[float, ...], ...]
    position_mask: tuple[bool, bool, bool] = (True, True, True)
    rotation: RotationMode = "full"
    rotation_mask: tuple[bool, bool, bool] = (True, True, True)

    @property
    def dim(self) -> int:
        rot = {"full": sum(self.rotation_mask), "axis": 2, "none": 0}[self.rotation]
        return sum(self.position_mask) + rot

    def relative_pose(self, data: pin.Data) -> pin.SE3:
        """Current ``T_a_b`` from the frame placements in `data`."""
        return data.oMf[self.frame_a].actInv(data.oMf[self.frame_b])

    def compute(self, model: pin.Model, data: pin.Data) -> Residual:
        """Residual and Jacobian (see the class docstring)."""
        T_ab = self.relative_pose(data)
        T_err = pin.SE3(np.array(self.T_a_b)).actInv(T_ab)
        J_b = pin.getFrameJacobian(model, data, self.frame_b, pin.LOCAL)
        J_a = pin.getFrameJacobian(model, data, self.frame_a, pin.LOCAL)
        J = J_b - T_ab.inverse().action @ J_a  # (6, nv) body velocity of T_a_b in b
        R = T_err.rotation
        errors = [T_err.translation[list(self.position_mask)]]
        jacobians = [(R @ J[:3])[list(self.position_mask)]]
        if self.rotation == "full":
            mask = list(self.rotation_mask)
            errors.append(pin.log3(R)[mask])
            jacobians.append((pin.Jlog3(R) @ J[3:])[mask])
        elif self.rotation == "axis":
            errors.append((R @ _EZ)[:2])
            jacobians.append((-R @ _skew(_EZ) @ J[3:])[:2])
        return Residual(np.concatenate(errors), np.vstack(jacobians))


def _matrix_tuple(T: npt.ArrayLike) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(x) for x in row) for row in np.asarray(T, dtype=np.float64))


def grasp_constraint(
    name: str, handle_frame: int, gripper_frame: int, symmetric: bool
) -> RelativePoseConstraint:
    """Gripper frame on the handle frame: 6-D, or 5-D with free rotation about z if symmetric."""
    return RelativePoseConstraint(
        name,
        handle_frame,
        gripper_frame,
        _matrix_tuple(np.eye(4)),
        rotation="axis" if symmetric else "full",
    )


def pregrasp_constraint(
    name: str,
    handle_frame: int,
    gripper_frame: int,
    symmetric: bool,
    approach_axis: npt.ArrayLike,
    distance_m: float,
) -> RelativePoseConstraint:
    """The grasp shifted back by `distance_m` along `approach_axis` (handle frame)."""
    T = np.eye(4)
    T[:3, 3] = -distance_m * np.asarray(approach_axis, dtype=np.float64)
    return RelativePoseConstraint(
        name,
        handle_frame,
        gripper_frame,
        _matrix_tuple(T),
        rotation="axis" if symmetric else "full",
    )


def placement_constraint(
    name: str, surface_frame: int, contact_frame: int, height_m: float = 0.0
) -> RelativePoseConstraint:
    """Object contact frame on a surface: height, roll and pitch (x, y, yaw free)."""
    T = np.eye(4)
    T[2, 3] = height_m
    return RelativePoseConstraint(
        name, surface_frame, contact_frame, _matrix_tuple(T), (False, False, True), "axis"
    )


def compute_leaf_constraint(
    constraint: RelativePoseConstraint, model: pin.Model, data: pin.Data
) -> RelativePoseConstraint:
    """The complement of `constraint`, fixed at the configuration in `data` (a leaf).

    The complement constrains what `constraint` leaves free: the unmasked translation
    components, and the unmasked rotation components (the angle about z for ``"axis"``).
    Together they fix the relative pose (e.g. placement + leaf: the object cannot move).
    """
    del model
    T_now = _matrix_tuple(constraint.relative_pose(data).homogeneous)
    position_mask = tuple(not m for m in constraint.position_mask)
    if constraint.rotation == "full":
        rotation, rotation_mask = "full", tuple(not m for m in constraint.rotation_mask)
    elif constraint.rotation == "axis":
        rotation, rotation_mask = "full", (False, False, True)
    else:
        rotation, rotation_mask = "full", (True, True, True)
    if not any(rotation_mask):
        rotation = "none"
    return replace(
        constraint,
        name=f"leaf of {constraint.name}",
        T_a_b=T_now,
        position_mask=position_mask,  # type: ignore[arg-type]
        rotation=rotation,  # type: ignore[arg-type]
        rotation_mask=rotation_mask,  # type: ignore[arg-type]
    )
