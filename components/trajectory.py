"""A trajectory from knots (t, q, v), evaluated the same way everywhere.

Between knots k and k+1 (duration h, τ = (t - t_k) / h), with Δ = difference(q_k, q_{k+1})
in the velocity space of the model:

    u(τ) = (τ³ - 2τ² + τ) h v_k + (-2τ³ + 3τ²) Δ + (τ³ - τ²) h v_{k+1}
    q(t) = integrate(q_k, u(τ)),   v(t) = dIntegrate/dv(q_k, u(τ)) · du/dt

(cubic Hermite in the tangent space at q_k). For the planar base this is exact on the
planner's pieces (each piece is a constant body twist: a straight line or a circular arc).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

import bus_schemas


class TrajectoryPoint(NamedTuple):
    """Configuration (nq,) and velocity (nv,) at one time (velocity of the base in its frame)."""

    q: npt.NDArray[np.float64]
    v: npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Knots of a time-parameterised path.

    Attributes:
        times_s: (k,) strictly increasing knot times from 0, in seconds.
        q: (k, nq) configurations.
        v: (k, nv) velocities at the knots (base velocity in the base frame).
    """

    times_s: npt.NDArray[np.float64]
    q: npt.NDArray[np.float64]
    v: npt.NDArray[np.float64]

    @property
    def duration_s(self) -> float:
        return float(self.times_s[-1])

    def evaluate(self, model: pin.Model, t_s: float) -> TrajectoryPoint:
        """q(t) and v(t); clamped to the first and last knots outside [0, duration]."""
        times = self.times_s
        if t_s <= times[0]:
            return TrajectoryPoint(self.q[0].copy(), self.v[0].copy())
        if t_s >= times[-1]:
            return TrajectoryPoint(self.q[-1].copy(), self.v[-1].copy())
        k = int(np.searchsorted(times, t_s, side="right")) - 1
        h = float(times[k + 1] - times[k])
        tau = (t_s - float(times[k])) / h
        delta = pin.difference(model, self.q[k], self.q[k + 1])
        a, b = self.v[k] * h, self.v[k + 1] * h
        u = (
            (tau**3 - 2 * tau**2 + tau) * a
            + (-2 * tau**3 + 3 * tau**2) * delta
            + (tau**3 - tau**2) * b
        )
        du = (
            (3 * tau**2 - 4 * tau + 1) * a
            + (-6 * tau**2 + 6 * tau) * delta
            + (3 * tau**2 - 2 * tau) * b
        ) / h
        q = pin.integrate(model, self.q[k], u)
        J = pin.dIntegrate(model, self.q[k], u, pin.ArgumentPosition.ARG1)
        return TrajectoryPoint(q, J @ du)


def trajectory_from_msg(msg: bus_schemas.Trajectory) -> Trajectory:
    """The trajectory carried by a `Plan` message."""
    return Trajectory(
        times_s=np.asarray(msg.times_s.to_numpy(), dtype=np.float64),
        q=np.asarray(msg.q.to_numpy(), dtype=np.float64),
        v=np.asarray(msg.v.to_numpy(), dtype=np.float64),
    )


def trajectory_to_msg(
    trajectory: Trajectory, joint_names: tuple[str, ...]
) -> bus_schemas.Trajectory:
    """The bus form of a trajectory (float64 arrays, evaluated identically after decoding)."""
    return bus_schemas.Trajectory(
        times_s=bus_schemas.from_numpy(trajectory.times_s, np.float64),
        q=bus_schemas.from_numpy(trajectory.q, np.float64),
        v=bus_schemas.from_numpy(trajectory.v, np.float64),
        joint_names=joint_names,
    )
