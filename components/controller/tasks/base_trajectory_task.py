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

import math

import numpy as np
import numpy.typing as npt

from components.controller.errors import InvalidControllerConfig
from components.controller.tasks.task import Reference, Task, TaskTerms
from components.robot_model import RobotModel

FloatArray = npt.NDArray[np.float64]

_SERIES_BELOW_RAD = 0.1  # |θ| under which P(θ) comes from its series (see `planar_log_terms`)


def planar_log_terms(
    q: FloatArray, q_ref: FloatArray, v_ref: FloatArray
) -> tuple[tuple[float, float, float], tuple[tuple[float, ...], ...], tuple[float, float, float]]:
    """e = log(T⁻¹ T*) of planar root poses, ∂e/∂v and ∂e/∂t, in closed form on SE(2).

    For planar poses the SE(3) error of eq. (1) has only the rows (v_x, v_y, ω_z), which are
    SE(2)'s log ξ = (ρ, θ) of M = T⁻¹T* = (R(θ), t): ρ = V(θ)⁻¹ t with V⁻¹ = [[A, −θ/2],
    [θ/2, A]], A = (θ/2) cot(θ/2). The SE(3) Jacobians restricted likewise are those of
    SE(2): ∂e/∂t = Jr⁻¹(ξ) ν* and ∂e/∂v = −Jl⁻¹(ξ) = −Jr⁻¹(−ξ), with

        Jr⁻¹(ξ) = [[A, −θ/2, ρ₂/2 − P ρ₁], [θ/2, A, −ρ₁/2 − P ρ₂], [0, 0, 1]],  P = (A − 1)/θ.

    In scalars this costs a few µs instead of the 4x4 poses, log6 and Jlog6 of the SE(3)
    path, and it is more accurate: pinocchio's Jlog6 is off by up to ~1e-9 at small angles,
    this by ~1e-16 (checked against 50-digit finite differences). P is its series below
    `_SERIES_BELOW_RAD`, where (A − 1)/θ would cancel.

    Args:
        q: Configuration; its first four entries are the root's (x, y, cos θ, sin θ).
        q_ref: Reference configuration, same layout.
        v_ref: Reference velocity; its first three entries are the root's body twist.

    Returns:
        The error (3,), the Jacobian w.r.t. the root's body velocity (3x3, rows of
        tuples) and ∂e/∂t (3,).
    """
    x, y, c, s = q[:4].tolist()
    x_ref, y_ref, c_ref, s_ref = q_ref[:4].tolist()
    n, n_ref = math.hypot(c, s), math.hypot(c_ref, s_ref)
    c, s, c_ref, s_ref = c / n, s / n, c_ref / n_ref, s_ref / n_ref
    dx, dy = x_ref - x, y_ref - y
    t1, t2 = c * dx + s * dy, c * dy - s * dx  # translation of M, in the current base frame
    theta = math.atan2(c * s_ref - s * c_ref, c * c_ref + s * s_ref)
    h = 0.5 * theta
    if abs(theta) < _SERIES_BELOW_RAD:
        # A − 1 = −θ²/12 − θ⁴/720 − θ⁶/30240 − θ⁸/1209600 − θ¹⁰/47900160 − …
        t = theta * theta
        P = -theta * (1 / 12 + t * (1 / 720 + t * (1 / 30240 + t * (1 / 1209600 + t / 47900160))))
        A = 1.0 + theta * P
    else:
        A = h / math.tan(h)
        P = (A - 1.0) / theta
    r1, r2 = A * t1 + h * t2, A * t2 - h * t1
    jacobian = ((-A, -h, P * r1 + 0.5 * r2), (h, -A, P * r2 - 0.5 * r1), (0.0, 0.0, -1.0))
    v1, v2, w = v_ref[:3].tolist()
    feedforward = (
        A * v1 - h * v2 + (0.5 * r2 - P * r1) * w,
        h * v1 + A * v2 - (0.5 * r1 + P * r2) * w,
        w,
    )
    return (r1, r2, theta), jacobian, feedforward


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
        self._nv = robot.model.nv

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
        """Error, Jacobian and desired rate (with the heading correction of e_y).

        The root joint's velocity is v[:3], so only the Jacobian's first three columns are
        not zero (see `planar_log_terms`).
        """
        error, J_root, feedforward = planar_log_terms(q, reference.q, reference.v)
        jacobian = np.zeros((3, self._nv))
        jacobian[:, :3] = J_root
        gain, e_y = self.gain, error[1]
        rate = (
            -gain * error[0] - feedforward[0],
            -gain * e_y - feedforward[1],
            -gain * error[2] - feedforward[2] - self.lateral_gain * reference.v.item(0) * e_y,
        )
        return TaskTerms(np.array(error), jacobian, np.array(rate))
