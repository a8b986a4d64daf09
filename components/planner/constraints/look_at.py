"""Camera look-at: the optical axis of a camera passes through a target point."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from components.planner.constraints.constraint_set import Residual


@dataclass(frozen=True)
class LookAtConstraint:
    """Target point on the camera's optical axis (z forward, x right, y down).

    With ``u`` the target point in the camera frame, the error is the normalised image
    coordinates ``(u_x / u_z, u_y / u_z)`` (dimensionless, tangent of the off-axis angle):
    zero when the point is in the image centre. Satisfied with the head's two joints.

    Attributes:
        name: Readable name.
        camera_frame: Optical frame id.
        target_frame: Frame id of the target point (a world-fixed frame for a fixed part).
        point: Target point in the target frame, in metres.
    """

    name: str
    camera_frame: int
    target_frame: int
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def point_in_camera(self, data: pin.Data) -> np.ndarray:
        """Target point in the camera frame (3,), in metres."""
        p_world = data.oMf[self.target_frame].act(np.array(self.point))
        return data.oMf[self.camera_frame].actInv(p_world)

    def compute(self, model: pin.Model, data: pin.Data) -> Residual:
        """Residual (2,) and Jacobian (2, nv)."""
        u = self.point_in_camera(data)
        J_c = pin.getFrameJacobian(model, data, self.camera_frame, pin.LOCAL)
        T_t = data.oMf[self.target_frame]
        J_t = pin.getFrameJacobian(model, data, self.target_frame, pin.LOCAL)
        # world velocity of the target point: R_wt (v_t + w_t x p)
        p = np.array(self.point)
        skew_p = np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])
        dp_world = T_t.rotation @ (J_t[:3] - skew_p @ J_t[3:])
        skew_u = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
        du = -J_c[:3] + skew_u @ J_c[3:] + data.oMf[self.camera_frame].rotation.T @ dp_world
        e = u[:2] / u[2]
        de = (du[:2] * u[2] - np.outer(u[:2], du[2])) / u[2] ** 2
        return Residual(e, de)
