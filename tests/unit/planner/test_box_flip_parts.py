"""Pieces of the box-flip planner: grasp frames, routes, balanced grasp and approach paths."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from components.planner.box_flip_problem import BoxFlipProblem, build_box_flip_problem
from components.planner.box_flip_routes import box_flip_routes
from components.planner.box_guides import along_local_z, hand_at, look_at_point
from components.planner.constraints import ConstraintSet
from components.planner.constraints.balance import support_margin
from components.planner.leaf_path import follow_guide
from components.planner.projector import project
from components.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parents[3] / "scenarios" / "box_flip.toml"
MIN_MARGIN_M = 0.03


@pytest.fixture(scope="module")
def problem() -> BoxFlipProblem:
    return build_box_flip_problem(load_scenario(SCENARIO))


def test_grasp_frame_sits_between_the_fingertips(problem: BoxFlipProblem) -> None:
    m = problem.model
    for side, fid in problem.gripper_frames.items():
        frame = m.frames[fid]
        base = m.frames[m.getFrameId(f"gripper_{side}_base_link")]
        T = base.placement.actInv(frame.placement)
        assert np.allclose(T.translation, (0.0, 0.0, -0.155))
        assert np.allclose(T.rotation[:, 2], (0.0, 0.0, -1.0))  # z along the fingers


def test_routes_try_one_hand_then_regrasps_then_two_hands_own_side_first(
    problem: BoxFlipProblem,
) -> None:
    routes = box_flip_routes(problem.graph)
    assert [r.name for r in routes[:2]] == [
        "one hand: left grasps box/left",
        "one hand: right grasps box/right",
    ]
    (hold,) = routes[0].holds
    assert [e.kind for e in hold.to_hold] == ["transit", "approach", "lift", "transfer"]
    assert [e.kind for e in hold.from_hold] == ["transfer", "place", "retreat", "transit"]
    assert [r.family for r in routes] == ["one hand"] * 4 + ["regrasp"] * 8 + ["two hands"] * 2
    regrasps = routes[4:12]
    assert regrasps[0].name == "regrasp: left grasps box/left, then right grasps box/right"
    for route in regrasps:  # the other gripper takes the box over
        first, second = route.holds
        assert first.grasps[0].gripper != second.grasps[0].gripper
        assert first.from_hold[-1].target == second.to_hold[0].source == "free"
    assert all(len(r.holds) == 1 and len(r.holds[0].grasps) == 2 for r in routes[12:])


def test_balanced_grasp_and_approach_line_keep_every_constraint(problem: BoxFlipProblem) -> None:
    p, m = problem, problem.model
    T_box = p.placements["start"]
    T_handle = T_box @ p.T_box_handle["box/left"]
    arm = [m.joints[j].idx_q for j in range(2, m.njoints) if m.names[j].startswith("arm_left")]
    cs = ConstraintSet(
        m, (*p.balance, hand_at(p, "left", T_handle), look_at_point(p, T_box[:3, 3]))
    )
    checker = p.checkers["on_table:start"]
    rng = np.random.default_rng(3)
    line = None
    for _ in range(60):  # the search's grasp sampling: the first grasp with a free line
        q = p.q_start.copy()
        q[arm] = rng.uniform(m.lowerPositionLimit[arm], m.upperPositionLimit[arm])
        out = project(cs, q, p.moving_v, p.bounds, p.config.projector)
        if out.converged and checker.is_valid(out.q, "approach"):
            line = follow_guide(
                p, out.q, lambda s: (hand_at(p, "left", along_local_z(T_handle, -0.08 * s)),),
                20, checker, "approach",
            )  # fmt: skip
            if line.path is not None:
                break
    assert line is not None and line.path is not None
    soles = ConstraintSet(m, p.balance[:2])
    data = m.createData()
    for q in line.path:
        assert soles.error(q) < 1e-4
        assert support_margin(p.robot, q, p.contacts) >= MIN_MARGIN_M
        assert p.bounds.contains(q)
        assert not [pair for pair in checker.colliding_pairs(q, "exact") if "box" not in pair]
    pin.framesForwardKinematics(m, data, line.path[0])
    err = pin.log6(pin.SE3(T_handle).actInv(data.oMf[p.gripper_frames["left"]])).vector
    assert np.max(np.abs(err)) < 1e-4
