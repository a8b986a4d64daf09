"""Box bounds on the command: velocity limits and position limits by velocity damping."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from components.controller.control_space import ControlSpace
from components.controller.errors import InvalidControllerConfig
from components.robot_model import RobotModel

FloatArray = npt.NDArray[np.float64]
IndexArray = npt.NDArray[np.intp]


@dataclass(frozen=True)
class LimitsConfig:
    """Command limits.

    Attributes:
        base_linear_speed_m_s: Bound on each linear component of the base command.
        base_angular_speed_rad_s: Bound on each angular component of the base command.
        joint_velocity_scale: Fraction of the URDF joint velocity limits allowed, in (0, 1].
        position_margin: Distance kept from the joint position limits (rad or m).
        position_horizon_s: A joint may only move towards a limit at a speed that keeps it
            inside within this time; must be at least the control period.
        keep_inside: Actuated joint positions (spec order; empty: none) the margins must
            leave inside: a joint's margin is at most its distance to the limit there. A
            posture the robot starts in at a limit (Talos' grippers, its head pitched down)
            would otherwise be pushed out of the margin at the first tick. The margin is at
            most half that distance, so such a joint is not blocked either.
    """

    base_linear_speed_m_s: float = 0.5
    base_angular_speed_rad_s: float = 1.0
    joint_velocity_scale: float = 1.0
    position_margin: float = 0.01
    position_horizon_s: float = 0.1
    keep_inside: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        positive = {
            "base_linear_speed_m_s": self.base_linear_speed_m_s,
            "base_angular_speed_rad_s": self.base_angular_speed_rad_s,
            "position_horizon_s": self.position_horizon_s,
        }
        for key, value in positive.items():
            if not (np.isfinite(value) and value > 0.0):
                raise InvalidControllerConfig(f"{key} must be finite and > 0, got {value}")
        if not 0.0 < self.joint_velocity_scale <= 1.0:
            raise InvalidControllerConfig(
                f"joint_velocity_scale must be in (0, 1], got {self.joint_velocity_scale}"
            )
        if self.position_margin < 0.0:
            raise InvalidControllerConfig(f"position_margin must be >= 0: {self.position_margin}")


class Bounds(NamedTuple):
    """lower ≤ u ≤ upper, (nu,) each; lower ≤ upper always; ±inf where unbounded."""

    lower: FloatArray
    upper: FloatArray


class LimitTables(NamedTuple):
    """Per-command constants of the bounds, computed once per robot."""

    speed: FloatArray  # (nu,) symmetric velocity bound
    joint_u: IndexArray  # indices in u of the position-limited joints
    joint_q: IndexArray  # their indices in q
    q_min: FloatArray  # their lower limits, margin included
    q_max: FloatArray  # their upper limits, margin included
    # the same over all of u, so that the bounds take a few whole-vector operations:
    neg_speed: FloatArray  # (nu,) −speed
    q_of_u: IndexArray  # (nu,) index in q of each command's joint (0 where none)
    q_min_of_u: FloatArray  # (nu,) q_min of each command's joint, −inf where none
    q_max_of_u: FloatArray  # (nu,) q_max of each command's joint, +inf where none


def build_limit_tables(robot: RobotModel, space: ControlSpace, config: LimitsConfig) -> LimitTables:
    """Velocity bounds of every command and the position limits of the actuated joints."""
    model = robot.model
    speed = np.full(space.nu, np.inf)
    if robot.spec.base == "planar":
        angular = [k for k in space.base_index if space.v_index[k] == 2]  # v = (vx, vy, wz)
        speed[list(space.base_index)] = config.base_linear_speed_m_s
        speed[angular] = config.base_angular_speed_rad_s
    v_limit = np.asarray(model.velocityLimit, dtype=np.float64)
    joint_v = np.array([space.v_index[k] for k in space.joint_index], dtype=np.intp)
    speed[list(space.joint_index)] = config.joint_velocity_scale * v_limit[joint_v]
    lo = np.asarray(model.lowerPositionLimit)[list(robot.actuated_q_index)]
    hi = np.asarray(model.upperPositionLimit)[list(robot.actuated_q_index)]
    finite = np.isfinite(lo) & np.isfinite(hi) & (hi - lo < 1e6)
    width = np.where(finite, hi - lo, 0.0)
    margin = np.minimum(config.position_margin, 0.25 * width)
    if config.keep_inside:
        inside = np.array(config.keep_inside, dtype=np.float64)
        if inside.shape != lo.shape:
            raise InvalidControllerConfig(
                f"keep_inside has {inside.shape[0]} positions for {lo.shape[0]} joints"
            )
        # half the room: a joint there may still move towards the limit, not block it at once
        room = 0.5 * np.maximum(np.minimum(inside - lo, hi - inside), 0.0)
        margin = np.where(finite, np.minimum(margin, room), margin)
    joint_u = np.array(space.joint_index, dtype=np.intp)[finite]
    joint_q = np.array(robot.actuated_q_index, dtype=np.intp)[finite]
    q_min, q_max = (lo + margin)[finite], (hi - margin)[finite]
    q_of_u = np.zeros(space.nu, dtype=np.intp)
    q_min_of_u, q_max_of_u = np.full(space.nu, -np.inf), np.full(space.nu, np.inf)
    q_of_u[joint_u], q_min_of_u[joint_u], q_max_of_u[joint_u] = joint_q, q_min, q_max
    return LimitTables(
        speed=speed,
        joint_u=joint_u,
        joint_q=joint_q,
        q_min=q_min,
        q_max=q_max,
        neg_speed=-speed,
        q_of_u=q_of_u,
        q_min_of_u=q_min_of_u,
        q_max_of_u=q_max_of_u,
    )


def compute_command_bounds(tables: LimitTables, q: FloatArray, config: LimitsConfig) -> Bounds:
    """Bounds on u at configuration q.

    A joint at q moving at u for `position_horizon_s` must stay inside [q_min, q_max]; a joint
    already outside may only move back, at most at its speed limit.
    """
    # where a command has no position limit, q_min = −inf and q_max = +inf leave its speed bound
    q_u = q.take(tables.q_of_u)
    h = config.position_horizon_s
    lower = np.maximum(tables.neg_speed, np.minimum((tables.q_min_of_u - q_u) / h, tables.speed))
    upper = np.minimum(tables.speed, np.maximum((tables.q_max_of_u - q_u) / h, lower))
    return Bounds(lower, upper)
