"""The pieces that make the search fast: broadphase checks, seeds, reach bound, bisection order."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from components.planner import build_problem
from components.planner.arm_motion import _bisection_order
from components.planner.problem import PlanningProblem
from components.planner.seeds import nominal_base, out_of_reach, pregrasp_seed
from components.scenario import load_scenario
from tests.unit.planner.conftest import SCENARIO


@pytest.fixture(scope="module")
def problem() -> PlanningProblem:
    return build_problem(load_scenario(SCENARIO))


def _at_base(problem: PlanningProblem, x: float, y: float, yaw: float, posture=None):
    q = problem.q_start.copy()
    q[:4] = (x, y, np.cos(yaw), np.sin(yaw))
    if posture is not None:
        q[problem.arm_q] = posture
    return q


def test_broadphase_agrees_with_every_pair(problem: PlanningProblem) -> None:
    rng = np.random.default_rng(3)
    idx = problem.arm_q
    lo, hi = problem.model.lowerPositionLimit[idx], problem.model.upperPositionLimit[idx]
    x, y, yaw = nominal_base(problem, problem.handles[0], problem.postures[0][1])
    outcomes = set()
    for k in range(120):
        q = _at_base(problem, x + rng.normal(0, 0.2), y + rng.normal(0, 0.2), yaw)
        q[idx] = rng.uniform(lo, hi) if k % 2 else problem.postures[0][1] + rng.normal(0, 0.3)
        q = problem.bounds.clip(q)
        for mode in ("base", "arm", "approach"):
            brute = problem.checker.colliding_pairs(q, mode) == []
            assert problem.checker.is_valid(q, mode) == brute, (k, mode)
            outcomes.add(brute)
    assert outcomes == {True, False}


def test_broadphase_keeps_the_security_margin(problem: PlanningProblem) -> None:
    """Drive the folded robot towards the stand: invalid (margin) before it touches."""
    checker, lo, hi = problem.checker, 1.0, 2.2
    for _ in range(30):  # bisection on x for the first exact contact
        mid = 0.5 * (lo + hi)
        touching = checker.colliding_pairs(_at_base(problem, mid, 0.0, 0.0), "exact") != []
        lo, hi = (lo, mid) if touching else (mid, hi)
    near = _at_base(problem, lo - 0.01, 0.0, 0.0)  # 1 cm short of contact, 2 cm margin
    assert checker.colliding_pairs(near, "exact") == []
    assert not checker.is_valid(near, "base") and not checker.is_valid(near, "arm")
    assert checker.is_valid(_at_base(problem, lo - 0.05, 0.0, 0.0), "base")


def test_nominal_base_puts_the_posture_on_the_handles(problem: PlanningProblem) -> None:
    handle, (_, posture) = problem.handles[0], problem.postures[0]
    q = _at_base(problem, *nominal_base(problem, handle, posture), posture)
    data = problem.model.createData()
    pin.framesForwardKinematics(problem.model, data, q)
    T_wg = data.oMf[problem.gripper_frame_id]
    T_wh = problem.model.frames[handle.frame_id].placement
    mids = [
        problem.model.frames[h.frame_id].placement.translation
        - 0.5 * h.pregrasp_distance_m * problem.model.frames[h.frame_id].placement.rotation[:, 2]
        for h in problem.handles
    ]
    assert np.allclose(T_wg.translation[:2], np.mean(mids, axis=0)[:2], atol=1e-9)
    a, g = T_wh.rotation[:2, 2], T_wg.rotation[:2, 2]
    assert a[0] * g[1] - a[1] * g[0] == pytest.approx(0.0, abs=1e-9) and a @ g > 0


def test_reach_bound_is_conservative(problem: PlanningProblem) -> None:
    handle = problem.handles[0]
    assert out_of_reach(problem, handle, problem.q_start)  # 2.2 m away
    x, y, yaw = nominal_base(problem, handle, problem.postures[0][1])
    assert not out_of_reach(problem, handle, _at_base(problem, x, y, yaw))


def test_seeds_start_at_the_nominal_postures_then_turn_random(problem: PlanningProblem) -> None:
    rng, handle = np.random.default_rng(0), problem.handles[1]
    q = _at_base(problem, 1.2, 0.3, 0.0, problem.postures[0][1] + 0.1)
    first = pregrasp_seed(problem, handle, q, rng, False, 0, 40)
    assert np.array_equal(first.q, q) and not first.move_base  # the current posture
    second = pregrasp_seed(problem, handle, q, rng, False, 1, 40)
    assert np.array_equal(second.q[problem.arm_q], problem.postures[0][1])
    last = pregrasp_seed(problem, handle, q, rng, True, 39, 40)
    assert last.move_base and not np.array_equal(last.q[:4], q[:4])


@pytest.mark.parametrize("steps", [1, 2, 3, 7, 16, 33])
def test_bisection_order_checks_every_step_once(steps: int) -> None:
    order = _bisection_order(steps)
    assert order[:2] == [0, steps] and sorted(order) == list(range(steps + 1))
