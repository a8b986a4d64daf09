"""Arm motions with the base fixed: straight, through a named posture, or by RRT-Connect.

Cheap attempts come first, each a few dozen validity checks: the straight joint-space
segment, then two straight segments through one of the scenario's named postures (nearest
to the goal first). RRT-Connect (`ompl_adapter.rrt_arm`) runs only when they all collide.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.collision import Mode
from components.planner.ompl_adapter import rrt_arm
from components.planner.problem import PlanningProblem


def _bisection_order(steps: int) -> list[int]:
    """0..steps, ends first, then midpoints of ever finer halvings (collisions found early)."""
    order, seen, level = [0, steps], {0, steps}, [(0, steps)]
    while level:
        finer = []
        for a, b in level:
            if b - a < 2:
                continue
            m = (a + b) // 2
            if m not in seen:
                seen.add(m)
                order.append(m)
            finer += [(a, m), (m, b)]
        level = finer
    return order


def segment_valid(
    problem: PlanningProblem,
    q0: npt.NDArray[np.float64],
    q1: npt.NDArray[np.float64],
    mode: Mode,
) -> bool:
    """Straight joint-space segment valid at the arm resolution (ends included).

    Every joint moves by at most `PlannerConfig.arm_resolution_rad` between two checked
    configurations; they are checked in bisection order, so a colliding segment is usually
    rejected after a few checks.
    """
    delta = pin.difference(problem.model, q0, q1)
    steps = max(1, int(np.ceil(np.max(np.abs(delta)) / problem.config.arm_resolution_rad)))
    return all(
        problem.checker.is_valid(pin.integrate(problem.model, q0, (k / steps) * delta), mode)
        for k in _bisection_order(steps)
    )


def _vias(
    problem: PlanningProblem, q_from: npt.NDArray[np.float64], q_to: npt.NDArray[np.float64]
) -> list[npt.NDArray[np.float64]]:
    """Named postures at the current base, nearest to the goal first (ties: file order)."""
    vias = []
    for _, posture in problem.postures:
        q = q_from.copy()
        q[problem.arm_q] = posture
        vias.append(q)
    return sorted(vias, key=lambda q: float(np.max(np.abs(q - q_to))))


def plan_arm(
    problem: PlanningProblem,
    q_from: npt.NDArray[np.float64],
    q_to: npt.NDArray[np.float64],
    seed: int,
) -> npt.NDArray[np.float64] | None:
    """Collision-free arm path (base fixed) from `q_from` to `q_to`, as waypoints (n, nq).

    Args:
        problem: The planning problem.
        q_from: (nq,) start configuration.
        q_to: (nq,) goal configuration, same base.
        seed: OMPL seed, used only if RRT-Connect runs.

    Returns:
        (n, nq) waypoints joined by straight segments, or None when the effort bound is
        reached.
    """
    if segment_valid(problem, q_from, q_to, "arm"):
        return np.array([q_from, q_to])
    for via in _vias(problem, q_from, q_to):
        if segment_valid(problem, via, q_to, "arm") and segment_valid(problem, q_from, via, "arm"):
            return np.array([q_from, via, q_to])
    return rrt_arm(problem, q_from, q_to, seed)
