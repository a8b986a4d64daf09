"""Between bus messages and the controller's vectors: q from a JointState (and a free-flyer's
RootEstimate), a JointCommand from u."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from bus_schemas import JointCommand, JointState, RootEstimate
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

    def configuration_of(
        self, joint_state: JointState, root: RootEstimate | None = None
    ) -> tuple[FloatArray | None, str]:
        """q = (base pose, encoder positions), or None and the reason it is invalid.

        The base pose is the odometry for a planar base, the root estimate's 6-D pose for a
        free flyer (its quaternion normalised). Joints of the message that the model does
        not actuate are ignored; every actuated joint must be there, and every value must be
        finite.
        """
        if self.robot.spec.base == "free_flyer":
            return self._free_flyer_configuration(joint_state, root)
        if joint_state.base_odometry is None and self.robot.spec.base == "planar":
            return None, "joint state has no base odometry"
        position, error = self._positions(joint_state)
        if position is None:
            return None, error
        odometry = joint_state.base_odometry
        base_pose = (
            (0.0, 0.0, 0.0) if odometry is None else (odometry.x_m, odometry.y_m, odometry.yaw_rad)
        )
        values = [*base_pose, *(position[n] for n in self.joint_names)]
        if not all(math.isfinite(x) for x in values):
            return None, "joint state has non-finite values"
        return self.robot.compose_q(base_pose, values[3:]), ""

    def _free_flyer_configuration(
        self, joint_state: JointState, root: RootEstimate | None
    ) -> tuple[FloatArray | None, str]:
        if root is None:
            return None, "no root estimate"
        position, error = self._positions(joint_state)
        if position is None:
            return None, error
        pose = (*root.pose.position_m, *root.pose.quaternion_xyzw)
        joints = [position[n] for n in self.joint_names]
        if not all(math.isfinite(x) for x in (*pose, *joints)):
            return None, "joint state or root estimate has non-finite values"
        norm = math.sqrt(sum(x * x for x in pose[3:]))
        if not 0.5 < norm < 2.0:
            return None, f"root estimate quaternion is not a rotation (norm {norm:.3g})"
        xyzw = [x / norm for x in pose[3:]]
        return self.robot.compose_q([*pose[:3], *xyzw], joints), ""

    def _positions(self, joint_state: JointState) -> tuple[dict[str, float] | None, str]:
        """Joint name -> position of a joint state that has every actuated joint."""
        if len(joint_state.names) != len(joint_state.positions_rad):
            return None, "joint state names and positions differ in length"
        position = dict(zip(joint_state.names, joint_state.positions_rad, strict=True))
        missing = [n for n in self.joint_names if n not in position]
        if missing:
            return None, f"joint state lacks actuated joints {missing}"
        return position, ""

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
        # a free flyer's root is not commanded: it moves by the legs on the ground
        base = u[self._base_u].tolist() if self.robot.spec.base == "planar" else []
        return JointCommand(
            header=stamp(now_ns),
            names=names,
            velocities_rad_s=tuple(float(joints.get(n, 0.0)) for n in names),
            base_linear_m_s=float(base[0]) if base else 0.0,
            base_angular_rad_s=float(base[-1]) if base else 0.0,
        )
