"""The command space: which components of the model velocity v the controller may set.

Tiago's base is a differential drive: it cannot slide sideways, so its command is the twist
(v, ω) = (v_x, ω_z) and v_y is not a QP variable at all (its column is removed from every
task Jacobian). A humanoid's free-flyer velocity stays a variable (the feet and CoM tasks
constrain it); a fixed base has no root velocity.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from components.controller.errors import InvalidControllerConfig, ShapeMismatch
from components.robot_model import RobotModel

FloatArray = npt.NDArray[np.float64]
BaseDrive = Literal["differential", "holonomic"]


@dataclass(frozen=True)
class ControlSpace:
    """u = v[v_index]; the other components of v are zero.

    Attributes:
        nv: Size of the model velocity.
        v_index: For each command variable, its index in v.
        base_index: Indices in u of the base command: (v, ω) for a differential drive,
            (vx, vy, ω) for a holonomic planar base, the 6-D twist for a free flyer.
        joint_index: Indices in u of the actuated joints, in the robot's spec order.
    """

    nv: int
    v_index: tuple[int, ...]
    base_index: tuple[int, ...]
    joint_index: tuple[int, ...]

    @classmethod
    def from_robot(cls, robot: RobotModel, drive: BaseDrive = "differential") -> ControlSpace:
        """Command space of `robot`.

        Args:
            robot: Robot model.
            drive: For a planar base: ``differential`` (no v_y) or ``holonomic``.

        Raises:
            InvalidControllerConfig: For an unknown drive.
        """
        if drive not in ("differential", "holonomic"):
            raise InvalidControllerConfig(f"unknown base drive {drive!r}")
        if robot.spec.base == "planar":
            root = (0, 2) if drive == "differential" else (0, 1, 2)
        else:
            root = tuple(range(robot.root_nv))
        v_index = (*root, *robot.actuated_v_index)
        if len(set(v_index)) != len(v_index) or len(v_index) > robot.model.nv:
            raise InvalidControllerConfig(f"inconsistent velocity layout: {v_index}")
        return cls(
            nv=robot.model.nv,
            v_index=v_index,
            base_index=tuple(range(len(root))),
            joint_index=tuple(range(len(root), len(v_index))),
        )

    @property
    def nu(self) -> int:
        """Number of command variables."""
        return len(self.v_index)

    def to_velocity(self, u: FloatArray) -> FloatArray:
        """Model velocity v (nv,) of a command u (nu,)."""
        if u.shape != (self.nu,):
            raise ShapeMismatch("command u", (self.nu,), u.shape)
        v = np.zeros(self.nv)
        v[list(self.v_index)] = u
        return v

    def restrict(self, J: FloatArray) -> FloatArray:
        """Columns of a Jacobian w.r.t. v that the command can move, (m, nu)."""
        return J[:, list(self.v_index)]
