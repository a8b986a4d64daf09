"""Where a standing humanoid's soles are: the plan's world put on the feet, the soles held.

A humanoid standing on both soles cannot move them; its root estimate carries a localisation
error (x, y, yaw), and its encoders small offsets. Two consequences for the system task:

* the plan lives in the planner's world, the estimate in the estimator's: at the first tick
  of a plan the controller takes the plan's world to be where the soles stand. The ANCHOR is
  the planar transform (x, y, yaw: the gravity direction of the estimate is kept) that puts
  the mid-sole frame of the measured configuration onto the plan's mid-sole frame at that
  tick; every later q is expressed in the plan's world through it (`anchored`). The CoM then
  follows the plan's CoM relative to the feet, whatever the localisation error.
* the soles' references are their poses at that tick (in the plan's world), held: a sole
  task pulling the model's soles onto the plan's would, with encoder offsets, ask the legs
  for a motion the ground forbids (a few mm inconsistency between the two feet, squeezed by
  stiff drives). Held where they stand, their errors start at zero; their position errors
  are not fed back (commands cannot slide a sole), their orientation errors are (a tipping
  sole is put back flat): `HumanoidFrames.sole_gains`.

A new plan takes a new support. The support is state (encodable numbers), not a cache.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.robot_model import RobotModel

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Support:
    """The support of one plan.

    Attributes:
        plan_generation: The plan it was taken for.
        anchor: (x m, y m, yaw rad) of the planar transform estimate world -> plan world.
        soles: (task name, T_world_sole in the plan's world as 16 floats row-major), held.
    """

    plan_generation: int
    anchor: tuple[float, float, float]
    soles: tuple[tuple[str, tuple[float, ...]], ...]

    def fixed_references(self) -> dict[str, FloatArray]:
        """The soles' references by task name (for `Reference.fixed`)."""
        return {name: np.array(T).reshape(4, 4) for name, T in self.soles}


def _planar(x: float, y: float, yaw: float) -> pin.SE3:
    c, s = math.cos(yaw), math.sin(yaw)
    return pin.SE3(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.array([x, y, 0.0]))


def _mid_sole(data: pin.Data, frame_ids: tuple[int, ...]) -> tuple[float, float, float]:
    """(x, y, heading) of the soles' mean position and mean heading."""
    placements = [data.oMf[f] for f in frame_ids]
    x = sum(float(p.translation[0]) for p in placements) / len(placements)
    y = sum(float(p.translation[1]) for p in placements) / len(placements)
    c = sum(float(p.rotation[0, 0]) for p in placements)
    s = sum(float(p.rotation[1, 0]) for p in placements)
    return x, y, math.atan2(s, c)


def anchored(q: FloatArray, anchor: tuple[float, float, float]) -> FloatArray:
    """q with its free-flyer root moved by the planar `anchor` (into the plan's world)."""
    root = pin.XYZQUATToSE3(q[:7])
    out = q.copy()
    out[:7] = pin.SE3ToXYZQUAT(_planar(*anchor) * root)
    return out


def take_support(
    robot: RobotModel,
    sole_tasks: tuple[tuple[str, str], ...],
    q: FloatArray,
    q_ref: FloatArray,
    plan_generation: int,
) -> Support:
    """The support at this tick (see the module docstring).

    Args:
        robot: Robot model (free-flyer root).
        sole_tasks: (task name, sole frame) of each foot task.
        q: Measured configuration (root from the estimate), (nq,).
        q_ref: The plan's configuration now, (nq,).
        plan_generation: The plan it is for.
    """
    model = robot.model
    data = model.createData()
    ids = tuple(int(model.getFrameId(frame)) for _, frame in sole_tasks)
    pin.framesForwardKinematics(model, data, q_ref)
    planned = _planar(*_mid_sole(data, ids))
    pin.framesForwardKinematics(model, data, q)
    measured = _planar(*_mid_sole(data, ids))
    A = planned * measured.inverse()
    anchor = (
        float(A.translation[0]),
        float(A.translation[1]),
        math.atan2(float(A.rotation[1, 0]), float(A.rotation[0, 0])),
    )
    pin.framesForwardKinematics(model, data, anchored(q, anchor))
    soles = tuple(
        (name, tuple(data.oMf[f].homogeneous.ravel().tolist()))
        for (name, _), f in zip(sole_tasks, ids, strict=True)
    )
    return Support(plan_generation, anchor, soles)


def reanchored(
    q: FloatArray,
    old: tuple[float, float, float] | None,
    new: tuple[float, float, float],
) -> FloatArray:
    """q anchored by `old` (None: not anchored) re-expressed with the anchor `new`."""
    if old is None:
        return anchored(q, new)
    root = pin.XYZQUATToSE3(q[:7])
    out = q.copy()
    out[:7] = pin.SE3ToXYZQUAT(_planar(*new) * _planar(*old).inverse() * root)
    return out
