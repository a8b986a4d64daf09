"""The mobile base follows its planned trajectory (a differential-drive base: v_y = 0).

Nonholonomy is handled in two places, documented here once:

* the controller's command space has no lateral base velocity (`ControlSpace` removes the v_y
  column from the QP variables), so no level can ask the wheels to slide sideways;
* the lateral error cannot be corrected directly, so its row gets weight 0 in the QP
  (`row_weights`) and it is corrected through the heading instead, as in Kanayama's tracking
  law: ė*_θ gets an extra −k_y v_ref e_y, i.e. ω = ω_ref + λ e_θ + k_y v_ref e_y. The row is
  still in the error (reported, and used by the Jacobian test).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.controller.errors import InvalidControllerConfig
from components.controller.tasks.se3_error import compute_se3_error
from components.controller.tasks.task import Reference, Task, TaskTerms
from components.robot_model import RobotModel

FloatArray = npt.NDArray[np.float64]

_PLANAR_ROWS = (0, 1, 5)  # vx, vy, wz inside a 6-D body twist


def _planar_pose(q: FloatArray) -> pin.SE3:
    c, s = q[2], q[3]
    n = np.hypot(c, s)
    R = np.array([[c / n, -s / n, 0.0], [s / n, c / n, 0.0], [0.0, 0.0, 1.0]])
    return pin.SE3(R, np.array([q[0], q[1], 0.0]))


class BaseTrajectoryTask(Task):
    """Planar pose of the base, error (e_x, e_y, e_θ) = planar part of log(T⁻¹ T*) (m, m, rad).

    The error is expressed in the current base frame (x forward, y left).
    """

    def __init__(
        self,
        robot: RobotModel,
        name: str = "base",
        *,
        gain: float = 1.0,
        lateral_gain: float = 4.0,
        lateral_weight: float = 0.0,
    ) -> None:
        """Build the task.

        Args:
            robot: Robot model with a planar root joint.
            name: Task name.
            gain: λ, in 1/s.
            lateral_gain: k_y of the heading correction of the lateral error, in 1/m.
            lateral_weight: QP weight of the lateral row (0: corrected through heading only;
                1 for a holonomic base).

        Raises:
            InvalidControllerConfig: If the robot's base is not planar.
        """
        super().__init__(name, gain)
        if robot.spec.base != "planar":
            raise InvalidControllerConfig(
                f"task {name!r} needs a planar base, robot {robot.spec.name!r} has "
                f"{robot.spec.base!r}"
            )
        self.lateral_gain = float(lateral_gain)
        self._weights = np.array([1.0, float(lateral_weight), 1.0])
        self._J_body = np.zeros((6, robot.model.nv))  # (6, nv)
        self._J_body[list(_PLANAR_ROWS), [0, 1, 2]] = 1.0

    @property
    def dim(self) -> int:
        return 3

    @property
    def linear_rows(self) -> tuple[int, ...]:
        return (0, 1)

    @property
    def angular_rows(self) -> tuple[int, ...]:
        return (2,)

    @property
    def row_weights(self) -> FloatArray:
        return self._weights

    def compute_terms(self, robot: RobotModel, q: FloatArray, reference: Reference) -> TaskTerms:
        """Error, Jacobian and desired rate (with the heading correction of e_y)."""
        nu_ref = np.zeros(6)
        nu_ref[list(_PLANAR_ROWS)] = reference.v[:3]
        terms = compute_se3_error(_planar_pose(q), _planar_pose(reference.q), self._J_body, nu_ref)
        rows = list(_PLANAR_ROWS)
        error = terms.error[rows]
        rate = -self.gain * error - terms.feedforward[rows]
        rate[2] -= self.lateral_gain * reference.v[0] * error[1]
        return TaskTerms(error, terms.jacobian[rows], rate)
