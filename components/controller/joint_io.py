"""Between bus messages and the controller's vectors: q from a JointState, a JointCommand from u."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from bus_schemas import JointCommand, JointState
from components.controller.control_space import ControlSpace
from components.robot_model import RobotModel
from components.runtime.contract import stamp

FloatArray = npt.NDArray[np.float64]


class JointLayout:
    """The robot's actuated joints by name, and the command layout (read-only).

    Args:
        robot: Robot model (planar base: its odometry is the root of q).
        space: Command space of the controller (differential base: u = (v, ω, joints...)).
    """

    def __init__(self, robot: RobotModel, space: ControlSpace) -> None:
        self.robot = robot
        self.space = space
        self.joint_names = robot.spec.actuated_joints
        self._joint_u = np.array(space.joint_index, dtype=np.intp)
        self._base_u = np.array(space.base_index, dtype=np.intp)

    def configuration_of(self, joint_state: JointState) -> tuple[FloatArray | None, str]:
        """q = (odometry base pose, encoder positions), or None and the reason it is invalid.

        Joints of the message that the model does not actuate are ignored; every actuated
        joint must be there, and every value must be finite.
        """
        if joint_state.base_odometry is None and self.robot.spec.base == "planar":
            return None, "joint state has no base odometry"
        if len(joint_state.names) != len(joint_state.positions_rad):
            return None, "joint state names and positions differ in length"
        position = dict(zip(joint_state.names, joint_state.positions_rad, strict=True))
        missing = [n for n in self.joint_names if n not in position]
        if missing:
            return None, f"joint state lacks actuated joints {missing}"
        odometry = joint_state.base_odometry
        root = (
            (0.0, 0.0, 0.0) if odometry is None else (odometry.x_m, odometry.y_m, odometry.yaw_rad)
        )
        values = [*root, *(position[n] for n in self.joint_names)]
        if not all(math.isfinite(x) for x in values):
            return None, "joint state has non-finite values"
        return self.robot.compose_q(root, values[3:]), ""

    def command_message(
        self, names: tuple[str, ...], u: FloatArray | None, now_ns: int
    ) -> JointCommand:
        """The command of `u` (None: zero) for the joints `names`, in that order.

        Joints of `names` the model does not actuate get a zero velocity.
        """
        if u is None:
            return JointCommand(
                header=stamp(now_ns), names=names, velocities_rad_s=(0.0,) * len(names)
            )
        joints = dict(zip(self.joint_names, u[self._joint_u].tolist(), strict=True))
        base = u[self._base_u].tolist()
        return JointCommand(
            header=stamp(now_ns),
            names=names,
            velocities_rad_s=tuple(float(joints.get(n, 0.0)) for n in names),
            base_linear_m_s=float(base[0]) if base else 0.0,
            base_angular_rad_s=float(base[-1]) if base else 0.0,
        )
