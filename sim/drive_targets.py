"""Position drives that follow a joint velocity command, shared by Tiago and Talos.

A real robot's joints are position-controlled: each physics step the commanded velocity is
integrated into the drive target (clipped to the joint limits; a joint that reaches a limit
stops) and is also the drive's velocity target, so a constant command is followed without lag.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
import sapien

from sim.errors import SimError


def clip_velocity_command(
    velocity: npt.ArrayLike, velocity_limit: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """A joint velocity command checked and clipped to the velocity limits.

    Args:
        velocity: Commanded joint velocities, (n,), rad/s or m/s.
        velocity_limit: Velocity limit of each joint, (n,).

    Raises:
        SimError: If the command has the wrong shape or a non-finite value.
    """
    v = np.asarray(velocity, dtype=np.float64)
    if v.shape != velocity_limit.shape or not np.all(np.isfinite(v)):
        raise SimError(f"joint velocity command must be {velocity_limit.shape} finite values")
    return np.clip(v, -velocity_limit, velocity_limit)


def integrate_targets(
    target: npt.NDArray[np.float64],
    velocity: npt.NDArray[np.float64],
    lower: npt.NDArray[np.float64],
    upper: npt.NDArray[np.float64],
    dt_s: float,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """One step of the command integration: (new targets, velocities; 0 where a limit stopped).

    Args:
        target: Current drive targets, (n,).
        velocity: Commanded velocities, (n,).
        lower: Lower joint limits, (n,).
        upper: Upper joint limits, (n,).
        dt_s: Physics step, in seconds.
    """
    moved = target + velocity * dt_s
    clipped = np.clip(moved, lower, upper)
    return clipped, np.where(clipped != moved, 0.0, velocity)


def apply_targets(
    joints: Sequence[sapien.physx.PhysxArticulationJoint],
    target: npt.NDArray[np.float64],
    velocity: npt.NDArray[np.float64],
) -> None:
    """Set each joint's drive position and velocity targets."""
    for joint, q, v in zip(joints, target, velocity, strict=True):
        joint.set_drive_target(float(q))
        joint.set_drive_velocity_target(float(v))
