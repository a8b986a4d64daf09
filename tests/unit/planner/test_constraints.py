"""Constraint Jacobians equal finite differences; projections satisfy their constraints."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from components.planner.constraints import (
    ConstraintSet,
    LookAtConstraint,
    RelativePoseConstraint,
    compute_leaf_constraint,
    grasp_constraint,
    placement_constraint,
    pregrasp_constraint,
)
from components.planner.projector import JointBounds, project
from components.robot_model import ExtraFrame, build_robot_model, tiago_spec
from tests.unit.planner.jacobians import assert_jacobian_matches_finite_differences

T_TIP = ((1.0, 0, 0, 0.0), (0, 1.0, 0, 0.0), (0, 0, 1.0, 0.2), (0, 0, 0, 1.0))


@pytest.fixture(scope="module")
def model() -> pin.Model:
    robot = build_robot_model(tiago_spec((ExtraFrame("tip", "arm_tool_link", T_TIP),)))
    m = pin.Model(robot.model)
    T_world_hole = pin.SE3(pin.rpy.rpyToMatrix(0.3, -1.4, 0.2), np.array([0.7, -0.1, 0.95]))
    m.addFrame(pin.Frame("hole", 0, 0, T_world_hole, pin.FrameType.OP_FRAME))
    # a "moving surface" on the torso to exercise both Jacobians of a relative pose
    torso = m.getFrameId("torso_lift_link")
    m.addFrame(
        pin.Frame(
            "shelf", m.frames[torso].parentJoint, torso, pin.SE3.Random(), pin.FrameType.OP_FRAME
        )
    )
    return m


def _random_q(m: pin.Model, rng: np.random.Generator) -> np.ndarray:
    lo = np.where(
        np.isfinite(m.lowerPositionLimit) & (m.lowerPositionLimit > -1e3), m.lowerPositionLimit, -1
    )
    hi = np.where(
        np.isfinite(m.upperPositionLimit) & (m.upperPositionLimit < 1e3), m.upperPositionLimit, 1
    )
    q = pin.randomConfiguration(m, lo, hi)
    yaw = rng.uniform(-np.pi, np.pi)
    q[:4] = (rng.uniform(-1, 1), rng.uniform(-1, 1), np.cos(yaw), np.sin(yaw))
    q[4:] = rng.uniform(lo[4:], hi[4:])
    return q


def _constraints(m: pin.Model) -> list:
    hole, tip, shelf = m.getFrameId("hole"), m.getFrameId("tip"), m.getFrameId("shelf")
    cam = m.getFrameId("xtion_rgb_optical_frame")
    return [
        grasp_constraint("grasp6", hole, tip, symmetric=False),
        grasp_constraint("grasp5", hole, tip, symmetric=True),
        pregrasp_constraint("pre", hole, tip, True, (0, 0, 1), 0.1),
        placement_constraint("place", shelf, tip, 0.02),
        RelativePoseConstraint(
            "partial", shelf, tip, T_TIP, (True, False, True), "full", (False, True, True)
        ),
        LookAtConstraint("look", cam, hole, (0.05, 0.02, 0.0)),
        LookAtConstraint("look_moving", cam, shelf, (0.3, 0.0, 0.1)),
    ]


@pytest.mark.parametrize("index", range(7))
def test_jacobian_matches_finite_differences(model: pin.Model, index: int) -> None:
    rng = np.random.default_rng(index)
    constraint = _constraints(model)[index]
    cs = ConstraintSet(model, (constraint,))
    for _ in range(5):
        assert_jacobian_matches_finite_differences(cs, _random_q(model, rng))


def test_leaf_constraint_complements_placement(model: pin.Model) -> None:
    rng = np.random.default_rng(7)
    place = _constraints(model)[3]
    cs = ConstraintSet(model, (place,))
    q = _random_q(model, rng)
    cs.compute(q)
    leaf = compute_leaf_constraint(place, model, cs.data)
    assert leaf.dim == 3 and place.dim == 3
    assert ConstraintSet(model, (leaf,)).error(q) < 1e-12


def test_projection_reaches_pregrasp_and_look_at(model: pin.Model) -> None:
    cs = ConstraintSet(model, tuple(_constraints(model)[i] for i in (2, 5)))
    bounds = JointBounds.from_model(model)
    q0 = pin.neutral(model)
    q0[:4] = (0.0, 0.0, 1.0, 0.0)
    q0[5:12] = (0.2, 0.3, -1.0, 1.5, 1.0, 0.0, 0.0)
    result = project(cs, q0, np.arange(model.nv), bounds)
    assert result.converged and result.error < 1e-6
    assert cs.error(result.q) < 1e-6
    assert bounds.contains(result.q)


def test_projection_respects_joint_limits_when_unreachable(model: pin.Model) -> None:
    far = pin.Model(model)
    far.addFrame(
        pin.Frame("far", 0, 0, pin.SE3(np.eye(3), np.array([5.0, 0, 1.0])), pin.FrameType.OP_FRAME)
    )
    cs = ConstraintSet(
        far, (grasp_constraint("g", far.getFrameId("far"), far.getFrameId("tip"), True),)
    )
    bounds = JointBounds.from_model(far)
    active = np.arange(3, far.nv)  # base locked
    result = project(cs, pin.neutral(far), active, bounds)
    assert not result.converged
    assert bounds.contains(result.q)
