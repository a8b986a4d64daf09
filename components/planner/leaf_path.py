"""Motions inside a leaf of the constraint graph, by projecting a densely sampled guide.

A leaf fixes what a motion must keep (both soles, the CoM, a held grasp); a *guide* says
where to go (a gripper or box pose per sample, or a straight line in the joints). Each
sample of the guide is projected from the previous configuration (a continuation: the
Newton steps are small, so the path stays on one branch), and the result is checked:

* converged (the leaf's and the guide's constraints hold to the projector's tolerance),
* no joint moved by more than `max_joint_jump_rad` from the previous sample,
* inside the joint limits (the projector clips; a guide may tighten them along its length,
  see `follow_guide`) and balanced with the required margin,
* collision-free for the checker and mode of the edge.

The first failing sample ends the motion with the reason, so a caller can try another
guide (the search's sampling) or another route.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.box_flip_problem import BoxFlipProblem
from components.planner.collision import CollisionChecker, Mode
from components.planner.constraints.balance import support_margin
from components.planner.constraints.constraint_set import Constraint, ConstraintSet
from components.planner.projector import JointBounds, project

Guide = Callable[[float], Sequence[Constraint]]  # s in [0, 1] -> the guide's constraints


class LeafPath(NamedTuple):
    """Outcome of a leaf motion.

    Attributes:
        path: (n, nq) samples from the start (included), or None on failure.
        reason: ``""`` on success, else ``not_converged``, ``jump``, ``unbalanced`` or
            ``in_collision`` (the first failing check).
        at: Path parameter of the failing sample (1.0 on success).
    """

    path: npt.NDArray[np.float64] | None
    reason: str
    at: float


def check_sample(
    problem: BoxFlipProblem,
    q_prev: npt.NDArray[np.float64],
    q: npt.NDArray[np.float64],
    checker: CollisionChecker,
    mode: Mode,
) -> str:
    """Why `q` may not follow `q_prev` on a path (``""`` when it may)."""
    jump = np.abs(pin.difference(problem.model, q_prev, q)[6:])
    if jump.size and float(jump.max()) > problem.config.max_joint_jump_rad:
        return "jump"
    if support_margin(problem.robot, q, problem.contacts) < problem.config.min_support_margin_m:
        return "unbalanced"
    if not checker.is_valid(q, mode):
        return "in_collision"
    return ""


def follow_guide(
    problem: BoxFlipProblem,
    q0: npt.NDArray[np.float64],
    guide: Guide,
    steps: int,
    checker: CollisionChecker,
    mode: Mode,
    active_v: npt.NDArray[np.int64] | None = None,
    *,
    bounds: JointBounds | None = None,
    end_bounds: JointBounds | None = None,
    posture: npt.NDArray[np.float64] | None = None,
) -> LeafPath:
    """Project ``guide(k / steps)`` for k = 1..steps, each from the previous sample.

    Args:
        problem: The problem (balance constraints, bounds, projector settings).
        q0: (nq,) start, on the leaf and on ``guide(0)``.
        guide: The guide's constraints as a function of the path parameter.
        steps: Number of samples after the start.
        checker: Collision checker of the edge's box place.
        mode: Checker mode of the edge.
        active_v: Degrees of freedom that move (default: every joint but the fingers).
        bounds: Joint limits of the samples (default: the problem's).
        end_bounds: When given, the limits move from `bounds` at s = 0 to these at s = 1
            (tighter ones: the joints outside them come in a little per sample, the others
            taking up the guide, so the motion ends inside them without a jump).
        posture: (nq,) the null-space pull's target (default: the problem's start posture).
    """
    active = problem.moving_v if active_v is None else active_v
    start = problem.bounds if bounds is None else bounds
    target = problem.q_start if posture is None else posture
    cs = ConstraintSet(problem.model, problem.balance)
    path, q = [q0], q0
    for k in range(1, steps + 1):
        s = k / steps
        cs.constraints = (*problem.balance, *guide(s))
        limits = start if end_bounds is None else start.towards(end_bounds, s)
        result = project(cs, q, active, limits, problem.config.projector, target)
        if not result.converged:
            return LeafPath(None, "not_converged", s)
        reason = check_sample(problem, q, result.q, checker, mode)
        if reason:
            return LeafPath(None, reason, s)
        q = result.q
        path.append(q)
    return LeafPath(np.array(path), "", 1.0)


def straight_balanced(
    problem: BoxFlipProblem,
    qa: npt.NDArray[np.float64],
    qb: npt.NDArray[np.float64],
    checker: CollisionChecker,
    mode: Mode = "arm",
) -> LeafPath:
    """Free motion from `qa` to `qb` (both balanced): straight in the joints, the root and
    legs re-projected onto balance at every sample (so both soles stay put)."""
    delta = pin.difference(problem.model, qa, qb)
    steps = max(1, int(np.ceil(np.max(np.abs(delta[6:])) / problem.config.transit_step_rad)))
    cs = ConstraintSet(problem.model, problem.balance)
    path, q = [qa], qa
    for k in range(1, steps + 1):
        guess = pin.integrate(problem.model, qa, (k / steps) * delta)
        result = project(
            cs, guess, problem.legs_v, problem.bounds, problem.config.projector, problem.q_start
        )
        if not result.converged:
            return LeafPath(None, "not_converged", k / steps)
        reason = check_sample(problem, q, result.q, checker, mode)
        if reason:
            return LeafPath(None, reason, k / steps)
        q = result.q
        path.append(q)
    return LeafPath(np.array(path), "", 1.0)
