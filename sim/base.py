"""Tiago's differential-drive base: (v, ω) commands integrated exactly, kinematic in PhysX.

The base root is fixed in PhysX and placed each physics step at the pose obtained by exact
unicycle integration of the command (the arc of constant v, ω over dt). This keeps physics
stable and cheap (no wheel-floor contact); contacts do not push the base, like a real base
whose wheels hold. Odometry reports the true pose plus the seeded localisation offset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class PlanarPose:
    """A base pose: position in metres, heading in radians."""

    x_m: float
    y_m: float
    yaw_rad: float


@dataclass(frozen=True)
class DiffDriveLimits:
    """Command limits of Tiago's base (commands beyond them are clipped).

    Attributes:
        v_m_s: Forward speed limit, in m/s.
        w_rad_s: Turn rate limit, in rad/s.
    """

    v_m_s: float = 1.0
    w_rad_s: float = 1.5


def integrate_unicycle(pose: PlanarPose, v_m_s: float, w_rad_s: float, dt_s: float) -> PlanarPose:
    """Exact integration of a unicycle at constant (v, ω) over `dt_s`.

    Args:
        pose: Start pose.
        v_m_s: Forward speed along the base x axis, in m/s.
        w_rad_s: Turn rate, in rad/s.
        dt_s: Duration, in seconds.

    Returns:
        The pose after `dt_s`; yaw wrapped to (-π, π].
    """
    yaw1 = pose.yaw_rad + w_rad_s * dt_s
    if abs(w_rad_s * dt_s) < 1e-9:
        mid = pose.yaw_rad + 0.5 * w_rad_s * dt_s
        dx, dy = v_m_s * dt_s * math.cos(mid), v_m_s * dt_s * math.sin(mid)
    else:
        r = v_m_s / w_rad_s
        dx = r * (math.sin(yaw1) - math.sin(pose.yaw_rad))
        dy = -r * (math.cos(yaw1) - math.cos(pose.yaw_rad))
    return PlanarPose(pose.x_m + dx, pose.y_m + dy, wrap_angle(yaw1))


def wrap_angle(angle_rad: float) -> float:
    """An angle wrapped to (-π, π]."""
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


def clip_command(v_m_s: float, w_rad_s: float, limits: DiffDriveLimits) -> tuple[float, float]:
    """(v, ω) clipped to the limits."""
    return (
        max(-limits.v_m_s, min(limits.v_m_s, v_m_s)),
        max(-limits.w_rad_s, min(limits.w_rad_s, w_rad_s)),
    )
