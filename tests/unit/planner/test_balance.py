"""Talos's quasi-static balance constraints, support margin and SRDF self-collision pairs."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from components.planner.collision import CollisionChecker
from components.planner.constraints import ConstraintSet
from components.planner.constraints.balance import (
    CenterOfMassConstraint,
    SoleContact,
    convex_hull,
    quasi_static_balance_constraints,
    signed_distance,
    sole_contacts,
    support_margin,
)
from components.planner.projector import JointBounds, project
from components.planner.srdf import (
    build_self_collision_checker,
    is_self_colliding,
    srdf_self_collision_pairs,
)
from components.robot_model import (
    RobotModel,
    build_robot_model,
    reference_configuration,
    srdf_path,
    talos_spec,
)
from tests.unit.planner.jacobians import assert_jacobian_matches_finite_differences

MIN_MARGIN_M = 0.03  # the balance margin


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return build_robot_model(talos_spec())


@pytest.fixture(scope="module")
def half_sitting(robot: RobotModel) -> np.ndarray:
    return reference_configuration(robot, "half_sitting")


@pytest.fixture(scope="module")
def contacts(robot: RobotModel) -> tuple[SoleContact, ...]:
    return sole_contacts(robot)


@pytest.fixture(scope="module")
def checker(robot: RobotModel) -> CollisionChecker:
    return build_self_collision_checker(robot)


def _q_index(robot: RobotModel, prefixes: tuple[str, ...]) -> np.ndarray:
    m = robot.model
    return np.array(
        [m.joints[j].idx_q for j in range(2, m.njoints) if m.names[j].startswith(prefixes)]
    )


def test_sole_rectangles_are_the_feet_footprint(contacts: tuple[SoleContact, ...]) -> None:
    left, right = contacts
    for c in contacts:
        length, width = np.diff(c.x_range_m)[0], np.diff(c.y_range_m)[0]
        assert 0.19 < length < 0.23 and 0.11 < width < 0.14  # Talos's foot, about 21 x 13 cm
        assert c.x_range_m[0] < 0 < c.x_range_m[1] and c.y_range_m[0] < 0 < c.y_range_m[1]
    assert left.x_range_m == right.x_range_m
    assert left.y_range_m == pytest.approx((-right.y_range_m[1], -right.y_range_m[0]), abs=1e-6)


def test_half_sitting_is_balanced_and_not_self_colliding(
    robot: RobotModel, half_sitting: np.ndarray, contacts, checker: CollisionChecker
) -> None:
    assert support_margin(robot, half_sitting, contacts) >= MIN_MARGIN_M
    assert not is_self_colliding(checker, half_sitting)
    assert not is_self_colliding(checker, half_sitting, "arm")  # with the 5 mm margin too
    soles = quasi_static_balance_constraints(robot, half_sitting, contacts)[:2]
    assert ConstraintSet(robot.model, soles).error(half_sitting) < 1e-12


def test_srdf_pairs_drop_disabled_ones_and_detect_crossed_legs(
    robot: RobotModel, half_sitting: np.ndarray, checker: CollisionChecker
) -> None:
    pairs = set(srdf_self_collision_pairs(robot.model, robot.collision_model, srdf_path(robot)))
    assert ("leg_left_1_link_0", "leg_left_2_link_0") not in pairs  # adjacent: SRDF disables
    assert ("leg_left_4_link_0", "leg_right_4_link_0") in pairs  # the knees can meet
    q = half_sitting.copy()
    q[robot.model.joints[robot.model.getJointId("leg_left_2_joint")].idx_q] = -0.4  # hip roll in
    assert is_self_colliding(checker, q)
    assert ("leg_left_4_link_0", "leg_right_4_link_0") in checker.colliding_pairs(q)


def test_signed_distance_to_a_square() -> None:
    points = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [0.5, 0.0]], dtype=float)
    square = convex_hull(points)
    assert len(square) == 4  # interior and collinear points dropped
    assert signed_distance((0.5, 0.5), square) == pytest.approx(0.5)
    assert signed_distance((0.9, 0.5), square) == pytest.approx(0.1)
    assert signed_distance((0.5, -0.25), square) == pytest.approx(-0.25)
    assert signed_distance((2.0, 2.0), square) == pytest.approx(-np.sqrt(2.0))


def test_projection_keeps_soles_fixed_and_com_inside(
    robot: RobotModel, half_sitting: np.ndarray, contacts
) -> None:
    model = robot.model
    constraints = quasi_static_balance_constraints(robot, half_sitting, contacts)
    balance, soles = ConstraintSet(model, constraints), ConstraintSet(model, constraints[:2])
    bounds = JointBounds.from_model(model)
    upper = _q_index(robot, ("torso", "arm", "gripper", "head"))
    legs = _q_index(robot, ("leg",))
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    rng = np.random.default_rng(10)
    for _ in range(20):
        q = half_sitting.copy()
        q[upper] = rng.uniform(lo[upper], hi[upper])  # arms and torso anywhere in their range
        q[legs] += rng.uniform(-0.1, 0.1, len(legs))  # legs and base off too: soles moved
        q[:3] += rng.uniform(-0.03, 0.03, 3)
        result = project(balance, q, np.arange(model.nv), bounds)
        assert result.converged
        assert soles.error(result.q) < 1e-6
        assert support_margin(robot, result.q, contacts) >= MIN_MARGIN_M
        assert bounds.contains(result.q)


def test_leaning_forward_moves_com_out_of_the_polygon(
    robot: RobotModel, half_sitting: np.ndarray, contacts
) -> None:
    model = robot.model
    soles = quasi_static_balance_constraints(robot, half_sitting, contacts)[:2]
    data = model.createData()
    pin.framesForwardKinematics(model, data, half_sitting)
    toe_x = data.oMf[robot.frame_id("left_sole_link")].translation[0] + contacts[0].x_range_m[1]
    lean = CenterOfMassConstraint("lean", (toe_x + 0.05, 0.0))  # 5 cm past the toes
    result = project(
        ConstraintSet(model, (*soles, lean)),
        half_sitting,
        np.arange(model.nv),
        JointBounds.from_model(model),
    )
    assert result.converged  # feet flat, body bent forward
    assert support_margin(robot, result.q, contacts) == pytest.approx(-0.05, abs=1e-6)


def test_jacobians_match_finite_differences(robot: RobotModel, half_sitting: np.ndarray) -> None:
    model = robot.model
    soles_then_com = quasi_static_balance_constraints(robot, half_sitting)
    # the CoM first too: its Jacobian must not disturb the frame Jacobians computed after it
    cs = ConstraintSet(model, (soles_then_com[2], *soles_then_com[:2]))
    lo = np.r_[-np.ones(7), model.lowerPositionLimit[7:]]
    hi = np.r_[np.ones(7), model.upperPositionLimit[7:]]
    pin.seed(3)
    for _ in range(3):  # random free-flyer orientation too
        assert_jacobian_matches_finite_differences(cs, pin.randomConfiguration(model, lo, hi))
