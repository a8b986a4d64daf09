"""Check a `Plan` message against the robot model before the controller follows it."""

from __future__ import annotations

import numpy as np

from bus_schemas import Plan
from components.robot_model import RobotModel
from components.trajectory import Trajectory, trajectory_from_msg


class PlanRejected(ValueError):
    """A plan the controller cannot follow (wrong joints, shapes or values)."""


def checked_trajectory(plan: Plan, robot: RobotModel) -> Trajectory:
    """The plan's trajectory, checked to fit `robot`.

    Raises:
        PlanRejected: If the joint names differ from the model's actuated joints, the arrays
            do not have the model's sizes, a value is not finite, the knot times do not
            increase strictly, or a part's interval is not finite.
    """
    msg = plan.trajectory
    expected = robot.spec.actuated_joints
    if tuple(msg.joint_names) != expected:
        raise PlanRejected(f"plan joints {msg.joint_names} differ from the model's {expected}")
    trajectory = trajectory_from_msg(msg)
    model = robot.model
    k = trajectory.times_s.shape[0] if trajectory.times_s.ndim == 1 else -1
    shapes = {
        "times_s": (trajectory.times_s.shape, (k,)),
        "q": (trajectory.q.shape, (k, model.nq)),
        "v": (trajectory.v.shape, (k, model.nv)),
    }
    for name, (got, want) in shapes.items():
        if k < 1 or got != want:
            raise PlanRejected(f"plan trajectory {name}: expected shape {want}, got {got}")
    for name in ("times_s", "q", "v"):
        if not np.all(np.isfinite(getattr(trajectory, name))):
            raise PlanRejected(f"plan trajectory {name} has non-finite values")
    if np.any(np.diff(trajectory.times_s) <= 0.0):
        raise PlanRejected("plan knot times must increase strictly")
    for i, part in enumerate(plan.parts):
        if not (np.isfinite(part.t_start_s) and np.isfinite(part.t_end_s)):
            raise PlanRejected(f"plan part {i} has a non-finite interval")
    return trajectory
