"""Straight approach of a gripper along a handle's axis, by projecting interpolated poses."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.constraints import ConstraintSet, RelativePoseConstraint
from components.planner.problem import HandleFrame, PlanningProblem
from components.planner.projector import project


class ApproachLine(NamedTuple):
    """Configurations from pre-grasp (first) to grasp (last), gripper moving along the axis.

    Attributes:
        q: (n, nq) projected knots (gripper pose exact at each, roll fixed to the pre-grasp's).
        tangents: (n, nv) dq/ds, s being the gripper's travel along the axis, in metres.
        s_m: (n,) travel from the pre-grasp, in metres.
    """

    q: npt.NDArray[np.float64]
    tangents: npt.NDArray[np.float64]
    s_m: npt.NDArray[np.float64]

    def reversed(self) -> ApproachLine:
        """The retreat: the same knots backwards."""
        return ApproachLine(
            self.q[::-1].copy(), -self.tangents[::-1], self.s_m[-1] - self.s_m[::-1]
        )


def _line_target(R0: npt.NDArray[np.float64], z: float) -> tuple[tuple[float, ...], ...]:
    T = np.eye(4)
    T[:3, :3] = R0
    T[2, 3] = z
    return tuple(tuple(float(x) for x in row) for row in T)


def line_constraint(problem: PlanningProblem, handle: HandleFrame) -> RelativePoseConstraint:
    """The approach edge's path constraint: gripper on the handle's axis, z axes aligned."""
    return RelativePoseConstraint(
        f"line {handle.name}",
        handle.frame_id,
        problem.gripper_frame_id,
        _line_target(np.eye(3), 0.0),
        (True, True, False),
        "axis",
    )


def _off_limits(
    problem: PlanningProblem, q: npt.NDArray[np.float64], v_idx: npt.NDArray[np.int64]
) -> npt.NDArray[np.bool_]:
    b = problem.bounds
    out = np.ones(len(v_idx), dtype=bool)
    for k, vi in enumerate(v_idx.tolist()):
        j = int(np.flatnonzero(b.v_index == vi)[0])
        x = q[b.q_index[j]]
        out[k] = b.lower[j] + 1e-7 < x < b.upper[j] - 1e-7
    return out


def _end_valid(
    problem: PlanningProblem,
    handle: HandleFrame,
    q_pre: npt.NDArray[np.float64],
    R0: npt.NDArray[np.float64],
    arm: npt.NDArray[np.int64],
) -> bool:
    """Early rejection: the grasp itself, projected straight from `q_pre`, is reachable and
    collision-free (most blocked or out-of-reach approaches fail here, at two checks' cost)."""
    c = RelativePoseConstraint(
        "grasp", handle.frame_id, problem.gripper_frame_id, _line_target(R0, 0.0)
    )
    end = project(
        ConstraintSet(problem.model, (c,)),
        q_pre,
        arm,
        problem.servo_bounds,
        problem.config.projector,
    )
    return end.converged and problem.checker.is_valid(end.q, "approach")


def compute_approach(
    problem: PlanningProblem, handle: HandleFrame, q_pre: npt.NDArray[np.float64]
) -> ApproachLine | None:
    """Knots from `q_pre` (on the pre-grasp) to the grasp, collision-free in ``approach`` mode.

    Only the 7 arm joints move (torso, head and base stay), so the camera does not move.
    Returns None when a knot does not project or collides (the grasp end is tried first).
    """
    model, d = problem.model, handle.pregrasp_distance_m
    arm = problem.arm_v[1:8]
    probe = ConstraintSet(model, ())
    probe.compute(q_pre)
    T_hg = probe.data.oMf[handle.frame_id].actInv(probe.data.oMf[problem.gripper_frame_id])
    R0 = T_hg.rotation
    if not _end_valid(problem, handle, q_pre, R0, arm):
        return None
    n = int(np.ceil(d / problem.config.approach_step_m)) + 1
    s = np.linspace(0.0, d, n)
    qs, tangents, q = [], [], q_pre.copy()
    cs = ConstraintSet(model, ())
    for k, sk in enumerate(s):
        c = RelativePoseConstraint(
            "approach", handle.frame_id, problem.gripper_frame_id, _line_target(R0, sk - d)
        )
        cs.constraints = (c,)
        if k > 0:
            result = project(cs, q, arm, problem.servo_bounds, problem.config.projector)
            if not result.converged:
                return None
            q = result.q
        if not problem.checker.is_valid(q, "approach"):
            return None
        free = arm[_off_limits(problem, q, arm)]  # a joint on its limit stays there
        J = cs.compute(q).jacobian[:, free]
        dq = np.zeros(model.nv)
        dq[free] = np.linalg.lstsq(J, np.array([0, 0, 1.0, 0, 0, 0]), rcond=None)[0]
        qs.append(q.copy())
        tangents.append(dq)
    return ApproachLine(np.array(qs), _path_tangents(model, qs, s, np.array(tangents)), s)


def _path_tangents(
    model: object,
    qs: list[npt.NDArray[np.float64]],
    s: npt.NDArray[np.float64],
    local: npt.NDArray[np.float64],
) -> npt.NDArray[np.float64]:
    """dq/ds consistent with the projected knots themselves (central differences; the
    least-squares tangents at the two ends): between dense knots the cubic Hermite then
    stays on the line to ~1e-6, where tangents that ignore the knots' own path did not."""
    out = local.copy()
    for k in range(1, len(qs) - 1):
        out[k] = pin.difference(model, qs[k - 1], qs[k + 1]) / (s[k + 1] - s[k - 1])
    return out
