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

from components.robot_model import RobotModel
from sim.errors import SimError
from sim.poses import from_sapien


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
    target: Sequence[float],
    velocity: Sequence[float],
    lower: Sequence[float],
    upper: Sequence[float],
    dt_s: float,
) -> tuple[list[float], list[float]]:
    """One step of the command integration: (new targets, velocities; 0 where a limit stopped).

    Python floats, not numpy: for a dozen joints, each numpy call costs more than the loop.
    The clipping is numpy's (``np.clip``: the bound unless the value is strictly inside), so
    the results are the same bits as ``np.clip(target + velocity * dt_s, lower, upper)``.

    Args:
        target: Current drive targets, (n,).
        velocity: Commanded velocities, (n,).
        lower: Lower joint limits, (n,).
        upper: Upper joint limits, (n,).
        dt_s: Physics step, in seconds.
    """
    targets, velocities = [], []
    for q, v, lo, hi in zip(target, velocity, lower, upper, strict=True):
        moved = q + v * dt_s
        above = moved if moved > lo else lo
        clipped = above if above < hi else hi
        targets.append(clipped)
        velocities.append(0.0 if clipped != moved else v)
    return targets, velocities


def apply_targets(
    joints: Sequence[sapien.physx.PhysxArticulationJoint],
    target: Sequence[float],
    velocity: Sequence[float],
) -> None:
    """Set each joint's drive position and velocity targets."""
    for joint, q, v in zip(joints, target, velocity, strict=True):
        joint.set_drive_target(q)
        joint.set_drive_velocity_target(v)


class JointDrives:
    """The actuated joints of an articulation, in spec order, following velocity commands.

    Holds the drive targets and the command; the joint state itself lives in PhysX.
    """

    def __init__(self, articulation: sapien.physx.PhysxArticulation, robot_model: RobotModel):
        """Match SAPIEN's active joints to the spec's actuated joints.

        Raises:
            SimError: If SAPIEN's joints differ from the spec's.
        """
        self.articulation = articulation
        self.names = robot_model.spec.actuated_joints
        active = [j.name for j in articulation.active_joints]
        missing = [n for n in self.names if n not in active]
        if missing or len(active) != len(self.names):
            raise SimError(
                f"SAPIEN joints {sorted(active)} differ from the spec ({missing} missing)"
            )
        self.to_sapien = np.array([active.index(n) for n in self.names])
        self.joints = [articulation.active_joints[i] for i in self.to_sapien]
        model = robot_model.model
        q_index, v_index = list(robot_model.actuated_q_index), list(robot_model.actuated_v_index)
        self.lower = np.asarray(model.lowerPositionLimit[q_index], dtype=np.float64)
        self.upper = np.asarray(model.upperPositionLimit[q_index], dtype=np.float64)
        self.velocity_limit = np.asarray(model.velocityLimit[v_index], dtype=np.float64)
        # the per-step state as Python floats (see `integrate_targets`)
        self._limits = (self.lower.tolist(), self.upper.tolist())
        self.target: list[float] = [0.0] * len(self.joints)
        self.velocity: list[float] = [0.0] * len(self.joints)

    def reset(self, q: npt.ArrayLike) -> None:
        """Teleport the joints to `q` (spec order, clipped to the limits) at rest, targets there."""
        q = np.clip(np.asarray(q, dtype=np.float64), self.lower, self.upper)
        qpos = np.zeros(len(q))
        qpos[self.to_sapien] = q
        self.articulation.set_qpos(qpos.astype(np.float32))
        self.articulation.set_qvel(np.zeros(len(q), dtype=np.float32))
        self.target = q.tolist()
        self.velocity = [0.0] * len(q)
        apply_targets(self.joints, self.target, self.velocity)

    def command(self, velocity: npt.ArrayLike) -> None:
        """Set the commanded joint velocities (spec order, rad/s or m/s; clipped to limits)."""
        self.velocity = clip_velocity_command(velocity, self.velocity_limit).tolist()

    def advance(self, dt_s: float) -> None:
        """Integrate the command into the drive targets for one physics step of `dt_s`."""
        self.target, self.velocity = integrate_targets(
            self.target, self.velocity, *self._limits, dt_s
        )
        apply_targets(self.joints, self.target, self.velocity)

    def positions(self) -> npt.NDArray[np.float64]:
        """True joint positions, spec order (rad or m)."""
        return np.asarray(self.articulation.get_qpos(), dtype=np.float64)[self.to_sapien]

    def velocities(self) -> npt.NDArray[np.float64]:
        """True joint velocities, spec order (rad/s or m/s)."""
        return np.asarray(self.articulation.get_qvel(), dtype=np.float64)[self.to_sapien]


class DrivenArticulation:
    """Mixin of a robot with `drives` (`JointDrives`) and `links` (name -> link): the joint
    and link accessors Tiago's and Talos' simulated robots share."""

    drives: JointDrives
    links: dict[str, sapien.physx.PhysxArticulationLinkComponent]

    def advance(self, dt_s: float) -> None:
        """Integrate the command into the drive targets for one physics step of `dt_s`."""
        self.drives.advance(dt_s)

    def joint_positions(self) -> npt.NDArray[np.float64]:
        """True joint positions, spec order (rad or m)."""
        return self.drives.positions()

    def joint_velocities(self) -> npt.NDArray[np.float64]:
        """True joint velocities, spec order (rad/s or m/s)."""
        return self.drives.velocities()

    def drive_targets(self) -> npt.NDArray[np.float64]:
        """Current drive targets, spec order."""
        return np.array(self.drives.target, dtype=np.float64)

    def link_pose(self, name: str) -> npt.NDArray[np.float64]:
        """World pose of a link, 4x4 (KeyError if absent)."""
        return from_sapien(self.links[name].entity_pose)
