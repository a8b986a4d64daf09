"""Start configurations of the pre-grasp projection: good postures first, random last.

A projection converges to the pre-grasp nearest its seed, so the order of the seeds decides
which pre-grasp is found. Seeds come, in order, from the current posture (base fixed only),
then the scenario's named postures (``pre_drill``...; with a new base, the base pose that
puts that posture's gripper on the pre-grasp), then noisy copies of those, and only the last
half of the attempts are uniformly random over the joint ranges (the fallback that keeps the
search complete in probability). Pre-grasps thus stay close to a nominal posture, and arm
motions between neighbouring holes stay short.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.problem import HandleFrame, PlanningProblem

_NOISE_RAD = 0.15  # joint noise of the perturbed seeds, rad (m for the torso)
_NOISE_BASE_M = 0.05
_NOISE_YAW_RAD = 0.1


class Seed(NamedTuple):
    """A seed configuration and whether the projection may move the base from it."""

    q: npt.NDArray[np.float64]
    move_base: bool


def _torso_arm(problem: PlanningProblem) -> npt.NDArray[np.int64]:
    return problem.arm_q[:8]  # the head is solved by the look-at


def nominal_postures(
    problem: PlanningProblem, q_current: npt.NDArray[np.float64], free_base: bool
) -> list[npt.NDArray[np.float64]]:
    """Actuated-joint postures to seed from: the current one (base fixed), then named ones."""
    current = q_current[problem.arm_q]
    named = [p for _, p in problem.postures]
    if free_base and np.allclose(current, problem.home):
        return named
    return [current, *named]


def _mid_approach(problem: PlanningProblem, handle: HandleFrame) -> npt.NDArray[np.float64]:
    T_wh = problem.model.frames[handle.frame_id].placement
    return T_wh.translation - 0.5 * handle.pregrasp_distance_m * T_wh.rotation[:, 2]


def nominal_base(
    problem: PlanningProblem, handle: HandleFrame, posture: npt.NDArray[np.float64]
) -> tuple[float, float, float]:
    """Base pose (x m, y m, yaw rad) from which `posture` serves `handle` and the next ones.

    The posture's gripper is placed at the centroid of the mid-approach points (half-way
    between pre-grasp and grasp) of `handle` and of the handles visited after it, so one
    base pose serves them all when they are close together; its approach axis is aligned
    with `handle`'s in the horizontal plane; the height is left to the torso (the
    projection fixes the rest).
    """
    q = problem.q_start.copy()
    q[:4] = (0.0, 0.0, 1.0, 0.0)
    q[problem.arm_q] = posture
    data = problem.model.createData()
    pin.framesForwardKinematics(problem.model, data, q)
    T_bg = data.oMf[problem.gripper_frame_id]
    T_wh = problem.model.frames[handle.frame_id].placement
    rest = problem.handles[problem.handles.index(handle) :]
    target = np.mean([_mid_approach(problem, h) for h in rest], axis=0)
    yaw = float(
        np.arctan2(T_wh.rotation[1, 2], T_wh.rotation[0, 2])
        - np.arctan2(T_bg.rotation[1, 2], T_bg.rotation[0, 2])
    )
    c, s = np.cos(yaw), np.sin(yaw)
    g = T_bg.translation
    return float(target[0] - (c * g[0] - s * g[1])), float(target[1] - (s * g[0] + c * g[1])), yaw


def _uniform(
    problem: PlanningProblem,
    handle: HandleFrame,
    q: npt.NDArray[np.float64],
    rng: np.random.Generator,
    free_base: bool,
) -> npt.NDArray[np.float64]:
    idx = _torso_arm(problem)
    lo, hi = problem.model.lowerPositionLimit[idx], problem.model.upperPositionLimit[idx]
    q[idx] = rng.uniform(lo, hi)
    if free_base:
        T = problem.model.frames[handle.frame_id].placement
        axis = T.rotation[:2, 2] / max(np.linalg.norm(T.rotation[:2, 2]), 1e-9)
        r = rng.uniform(*problem.config.base_distance_m)
        lateral = rng.uniform(-0.35, 0.35)
        xy = T.translation[:2] - r * axis + lateral * np.array([-axis[1], axis[0]])
        yaw = np.arctan2(axis[1], axis[0]) + rng.uniform(-0.8, 0.8)
        q[:4] = (xy[0], xy[1], np.cos(yaw), np.sin(yaw))
    return q


def pregrasp_seed(
    problem: PlanningProblem,
    handle: HandleFrame,
    q_current: npt.NDArray[np.float64],
    rng: np.random.Generator,
    free_base: bool,
    attempt: int,
    attempts: int,
) -> Seed:
    """The seed of attempt `attempt` (0-based) out of `attempts` (see the module docstring).

    With `free_base`, seeds from a named posture come with their nominal base pose, which
    the projection keeps (`Seed.move_base` False); uniformly random seeds let it move.

    Args:
        problem: The planning problem.
        handle: The handle whose pre-grasp is sought.
        q_current: (nq,) current configuration (its base is kept unless `free_base`).
        rng: Random generator (the only source of randomness).
        free_base: Whether the base pose is part of the seed.
        attempt: Attempt index.
        attempts: Number of attempts in the series.

    Returns:
        The seed.
    """
    q = q_current.copy()
    nominals = nominal_postures(problem, q_current, free_base)
    if not nominals or attempt >= max(len(nominals), attempts // 2):
        return Seed(_uniform(problem, handle, q, rng, free_base), free_base)
    posture = nominals[attempt % len(nominals)]
    q[problem.arm_q] = posture
    idx = _torso_arm(problem)
    noisy = attempt >= len(nominals)
    if noisy:
        lo, hi = problem.model.lowerPositionLimit[idx], problem.model.upperPositionLimit[idx]
        q[idx] = np.clip(q[idx] + rng.normal(0.0, _NOISE_RAD, len(idx)), lo, hi)
    if free_base:
        x, y, yaw = nominal_base(problem, handle, posture)
        if noisy:
            x, y = x + rng.normal(0.0, _NOISE_BASE_M), y + rng.normal(0.0, _NOISE_BASE_M)
            yaw += rng.normal(0.0, _NOISE_YAW_RAD)
        q[:4] = (x, y, np.cos(yaw), np.sin(yaw))
    return Seed(q, False)


def reach_bound_m(problem: PlanningProblem) -> float:
    """Upper bound of the distance from the first arm joint to the gripper, in metres."""
    model = problem.model
    arm_joint = _first_arm_joint(problem)
    frame = model.frames[problem.gripper_frame_id]
    total, joint = float(np.linalg.norm(frame.placement.translation)), frame.parentJoint
    while joint != arm_joint and joint > 0:
        total += float(np.linalg.norm(model.jointPlacements[joint].translation))
        joint = model.parents[joint]
    return total


def _first_arm_joint(problem: PlanningProblem) -> int:
    q_index = int(problem.arm_q[1])
    return next(j for j in range(1, problem.model.njoints) if problem.model.idx_qs[j] == q_index)


def out_of_reach(problem: PlanningProblem, handle: HandleFrame, q: npt.NDArray[np.float64]) -> bool:
    """True when no torso height brings the pre-grasp within the arm's reach (base as in q).

    The first arm joint rides on the (vertical) torso lift; its origin is computed at the
    torso's two limits and the pre-grasp's distance to that vertical segment compared with
    `reach_bound_m`. Conservative: False does not mean reachable.
    """
    model, data = problem.model, problem.model.createData()
    joint = _first_arm_joint(problem)
    ends = []
    for limit in (model.lowerPositionLimit, model.upperPositionLimit):
        qq = q.copy()
        qq[problem.arm_q[0]] = limit[problem.arm_q[0]]
        pin.forwardKinematics(model, data, qq)
        ends.append(data.oMi[joint].translation.copy())
    T_wh = model.frames[handle.frame_id].placement
    p = T_wh.translation - handle.pregrasp_distance_m * T_wh.rotation[:, 2]
    a, b = ends
    t = float(np.clip(np.dot(p - a, b - a) / max(np.dot(b - a, b - a), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * (b - a)))) > reach_bound_m(problem)
