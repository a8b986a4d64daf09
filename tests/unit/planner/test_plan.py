"""A deburring plan, re-checked independently; determinism; expected failures as data."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pinocchio as pin
import pytest

from components.planner import PlanFailure, PlannedPath, build_problem, plan_scenario, plan_task
from components.planner.approach import line_constraint
from components.planner.constraints import ConstraintSet
from components.planner.errors import InvalidPlanningInput
from components.planner.problem import PlanningProblem
from components.scenario import Hole, Obstacle, Pose, load_scenario
from tests.unit.planner.conftest import SCENARIO

SEED = 5


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(SCENARIO)


@pytest.fixture(scope="module")
def problem(scenario) -> PlanningProblem:
    return build_problem(scenario)


@pytest.fixture(scope="module")
def plan(problem: PlanningProblem) -> PlannedPath:
    result = plan_task(problem, SEED)
    assert isinstance(result, PlannedPath), result
    return result


def _samples(problem: PlanningProblem, plan: PlannedPath, dt: float = 0.004):
    times = np.arange(0.0, plan.trajectory.duration_s, dt)
    return times, [plan.trajectory.evaluate(problem.model, float(t)) for t in times]


def test_parts_cover_the_trajectory_and_visit_every_hole(problem, plan) -> None:
    parts = plan.parts
    assert parts[0].t_start_s == 0.0 and parts[-1].t_end_s == pytest.approx(
        plan.trajectory.duration_s
    )
    for a, b in itertools.pairwise(parts):
        assert a.t_end_s == b.t_start_s
    approached = [p.handle for p in parts if p.kind == "approach"]
    assert approached == [h.name for h in problem.handles]
    assert [p.kind for p in parts].count("retreat") == len(problem.handles)
    end = plan.trajectory.q[-1]
    assert np.allclose(end[problem.arm_q], problem.home)


def test_dense_collision_check(problem, plan) -> None:
    data = problem.model.createData()
    times, points = _samples(problem, plan)
    insert = [(p.t_start_s, p.t_end_s) for p in plan.parts if p.kind in ("approach", "retreat")]
    last, checked = None, 0
    for t, (q, _) in zip(times, points, strict=True):
        pin.framesForwardKinematics(problem.model, data, q)
        tip = data.oMf[problem.gripper_frame_id].translation.copy()
        if last is not None:
            assert np.linalg.norm(tip - last) <= 0.005  # sampling fine enough
        last = tip
        mode = "exact_insert" if any(a <= t <= b for a, b in insert) else "exact"
        assert problem.checker.colliding_pairs(q, mode) == [], t
        checked += 1
    assert checked > 1000


def test_straight_lines_satisfy_the_line_constraint(problem, plan) -> None:
    for part in plan.parts:
        if part.kind not in ("approach", "retreat"):
            continue
        cs = ConstraintSet(problem.model, (line_constraint(problem, problem.handle(part.handle)),))
        for t in np.linspace(part.t_start_s, part.t_end_s, 200):
            q, _ = plan.trajectory.evaluate(problem.model, float(t))
            assert cs.error(q) <= 1e-5


def test_limits_respected(problem, plan) -> None:
    m = problem.model
    lo, hi = m.lowerPositionLimit[problem.arm_q], m.upperPositionLimit[problem.arm_q]
    v_lim = np.r_[problem.v_max[:3], np.asarray(m.velocityLimit)[3:]]
    dt = 0.004
    _, points = _samples(problem, plan, dt)
    qs = np.array([p.q for p in points])
    vs = np.array([p.v for p in points])
    assert np.all(qs[:, problem.arm_q] >= lo - 1e-9) and np.all(qs[:, problem.arm_q] <= hi + 1e-9)
    assert np.all(np.abs(vs) <= v_lim * (1 + 1e-6) + 1e-9)
    acc = np.diff(vs, axis=0) / dt
    assert np.all(np.abs(acc) <= problem.a_max * 1.1 + 1e-6)
    assert np.max(np.abs(vs[:, 1])) < 0.01  # differential drive: no lateral base velocity


def test_velocity_is_the_derivative_of_position(problem, plan) -> None:
    traj, h = plan.trajectory, 1e-6
    for t in np.linspace(0.1, traj.duration_s - 0.1, 50):
        q0, v = traj.evaluate(problem.model, float(t))
        q1, _ = traj.evaluate(problem.model, float(t) + h)
        assert np.allclose(pin.difference(problem.model, q0, q1) / h, v, atol=1e-4)


def test_same_seed_same_plan_bit_for_bit(problem, plan) -> None:
    again = plan_task(problem, SEED)
    assert isinstance(again, PlannedPath)
    for name in ("times_s", "q", "v"):
        assert getattr(again.trajectory, name).tobytes() == getattr(plan.trajectory, name).tobytes()
    assert again.parts == plan.parts


def _with_hole(scenario, hole: Hole):
    part = dataclasses.replace(scenario.part, holes=(hole,))
    return dataclasses.replace(scenario, task=dataclasses.replace(scenario.deburring, part=part))


def test_out_of_reach_hole_is_a_failure_naming_it(scenario) -> None:
    bad = _with_hole(scenario, Hole("sky", (0.0, 1.6), (0.0, 0.0, -1.0), 0.01, 0.015))
    result = plan_scenario(bad, 0)
    assert isinstance(result, PlanFailure)
    assert result.subject == "sky" and result.reason == "out_of_reach"


def test_blocked_hole_is_a_failure_naming_it(scenario) -> None:
    h1 = scenario.part.holes[0]
    T = scenario.part.T_world_hole(h1.name)
    wall = Obstacle(
        "wall", (0.02, 0.4, 0.4), Pose(tuple(T[:3, 3] - 0.06 * T[:3, 2]))
    )  # 6 cm in front
    bad = dataclasses.replace(_with_hole(scenario, h1), obstacles=(*scenario.obstacles, wall))
    result = plan_scenario(bad, 0)
    assert isinstance(result, PlanFailure)
    assert result.subject == h1.name and result.reason in ("in_collision", "approach_blocked")


def test_invalid_input_names_the_field(scenario) -> None:
    with pytest.raises(InvalidPlanningInput) as err:
        plan_scenario(scenario, -1)
    assert err.value.field == "seed"


def test_hole_whose_tags_cannot_be_seen_is_a_failure_naming_it(scenario) -> None:
    # The part's tags spread 3 m apart: no head pose keeps them all in the image while the
    # tool is at the hole, so visual servoing could not run there.
    far = tuple(
        dataclasses.replace(t, pose=Pose((1.5 * sx, 0.19, 0.0005)))
        for t, sx in zip(scenario.part.tags, (-1, 1, -1, 1), strict=False)
    )
    part = dataclasses.replace(scenario.part, holes=scenario.part.holes[:1], tags=far)
    task = dataclasses.replace(scenario.deburring, part=part)
    result = plan_scenario(dataclasses.replace(scenario, task=task), 0)
    assert isinstance(result, PlanFailure)
    assert result.subject == scenario.part.holes[0].name and result.reason == "not_visible"
