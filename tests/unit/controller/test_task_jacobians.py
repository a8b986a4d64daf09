"""Every task class: J equals finite differences of e, and ė* + λe equals −∂e/∂t (STYLE §5.12)."""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import pinocchio as pin
import pytest

from components.controller.tasks import (
    BaseTrajectoryTask,
    ComTask,
    FramePoseTask,
    PostureTask,
    Reference,
    RelativePoseTask,
    Task,
)
from components.robot_model import RobotModel

from .helpers import (
    FloatArray,
    finite_difference,
    homogeneous,
    random_configuration,
    random_velocity,
    talos,
    tiago,
)


class Case(NamedTuple):
    robot: RobotModel
    task: Task
    # measurement as a function of q (perfect sensor up to a constant world-side error)
    measure: Callable[[FloatArray], dict[str, FloatArray]] | None = None


def _hole() -> FloatArray:
    return homogeneous(pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.4, 0.3), np.array([1.2, 0.3, 0.9])))


def tiago_frame_pose() -> Case:
    return Case(tiago(), FramePoseTask(tiago(), "tool", "drill_tip", gain=2.0))


def tiago_tool_in_hole() -> Case:
    task = RelativePoseTask(tiago(), "tool_in_hole", "drill_tip", T_world_target=_hole())
    return Case(tiago(), task)


def tiago_tool_in_head() -> Case:
    task = RelativePoseTask(tiago(), "tool_in_head", "drill_tip", relative_to="head_2_link")
    return Case(tiago(), task)


def tiago_measured_tool_in_hole() -> Case:
    robot = tiago()
    task = RelativePoseTask(
        robot, "tool_in_hole", "drill_tip", T_world_target=_hole(), measured=True, gain=3.0
    )
    # the true hole is 4 cm and 3 degrees away from where the model thinks it is
    L = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, 0.05), np.array([0.04, -0.02, 0.01]))

    def measure(q: FloatArray) -> dict[str, FloatArray]:
        return {task.name: homogeneous(L * task.compute_model_pose(robot, q))}

    return Case(robot, task, measure)


def tiago_base() -> Case:
    return Case(tiago(), BaseTrajectoryTask(tiago(), gain=1.5, lateral_gain=0.0))


def tiago_posture() -> Case:
    return Case(tiago(), PostureTask(tiago(), gain=0.7))


def talos_com() -> Case:
    return Case(talos(), ComTask(talos(), gain=1.0))


def talos_left_sole() -> Case:
    return Case(talos(), FramePoseTask(talos(), "left_sole", "left_sole_link"))


def talos_gripper_in_sole() -> Case:
    robot = talos()
    task = RelativePoseTask(robot, "hand", "gripper_left_base_link", relative_to="right_sole_link")
    return Case(robot, task)


ALL_TASK_FACTORIES = [
    tiago_frame_pose,
    tiago_tool_in_hole,
    tiago_tool_in_head,
    tiago_measured_tool_in_hole,
    tiago_base,
    tiago_posture,
    talos_com,
    talos_left_sole,
    talos_gripper_in_sole,
]


def _reference(case: Case, q: FloatArray, q_ref: FloatArray, v_ref: FloatArray) -> Reference:
    return Reference(q_ref, v_ref, case.measure(q) if case.measure else {})


@pytest.mark.parametrize("factory", ALL_TASK_FACTORIES, ids=lambda f: f.__name__)
def test_jacobian_matches_finite_differences(factory: Callable[[], Case], rng) -> None:
    case = factory()
    robot, task = case.robot, case.task
    for _ in range(6):
        q_ref = random_configuration(robot, rng)
        v_ref = random_velocity(robot, rng)
        # close enough to the reference that log6 stays away from its singularity at π
        q = pin.integrate(robot.model, q_ref, random_velocity(robot, rng, 0.15))
        J = task.compute_jacobian(robot, q, _reference(case, q, q_ref, v_ref))

        def error_of(x: FloatArray, q_ref=q_ref, v_ref=v_ref) -> FloatArray:
            return task.compute_error(robot, x, _reference(case, x, q_ref, v_ref))

        J_fd = finite_difference(error_of, robot, q)
        assert J.shape == (task.dim, robot.model.nv)
        np.testing.assert_allclose(J, J_fd, atol=1e-5)


@pytest.mark.parametrize("factory", ALL_TASK_FACTORIES, ids=lambda f: f.__name__)
def test_desired_rate_is_minus_gain_error_minus_time_derivative(
    factory: Callable[[], Case], rng
) -> None:
    case = factory()
    robot, task, h = case.robot, case.task, 1e-6
    for _ in range(4):
        q_ref = random_configuration(robot, rng)
        v_ref = random_velocity(robot, rng)
        q = pin.integrate(robot.model, q_ref, random_velocity(robot, rng, 0.15))
        measurements = case.measure(q) if case.measure else {}

        def error_at(dt: float, q=q, q_ref=q_ref, v_ref=v_ref, measurements=measurements):
            moved = pin.integrate(robot.model, q_ref, v_ref * dt)
            return task.compute_error(robot, q, Reference(moved, v_ref, measurements))

        de_dt = (error_at(h) - error_at(-h)) / (2.0 * h)
        terms = task.compute_terms(robot, q, Reference(q_ref, v_ref, measurements))
        np.testing.assert_allclose(terms.desired_rate + task.gain * terms.error, -de_dt, atol=1e-5)


@pytest.mark.parametrize("factory", ALL_TASK_FACTORIES, ids=lambda f: f.__name__)
def test_following_the_plan_exactly_keeps_the_error_at_zero(factory, rng) -> None:
    case = factory()
    robot, task = case.robot, case.task
    if case.measure is not None:
        pytest.skip("a measured task sees the world-side error by design")
    q_ref = random_configuration(robot, rng)
    v_ref = random_velocity(robot, rng)
    terms = task.compute_terms(robot, q_ref, Reference(q_ref, v_ref))
    np.testing.assert_allclose(terms.error, 0.0, atol=1e-12)
    # J v_ref = ė* : the plan's own velocity realises the desired error rate
    np.testing.assert_allclose(terms.jacobian @ v_ref, terms.desired_rate, atol=1e-10)


def test_a_sole_task_with_row_gains_gives_each_row_its_own_rate(rng) -> None:
    robot = talos()
    gains = (0.0, 0.5, 1.0, 2.0, 3.0, 4.0)
    split = FramePoseTask(robot, "sole", "left_sole_link", row_gains=gains)
    q_ref = random_configuration(robot, rng)
    v_ref = random_velocity(robot, rng)
    q = pin.integrate(robot.model, q_ref, random_velocity(robot, rng, 0.15))
    reference = Reference(q_ref, v_ref)
    terms = split.compute_terms(robot, q, reference)
    assert np.all(np.abs(terms.error) > 1e-4)  # every row is checked below, none vacuously
    for row, gain in enumerate(gains):
        plain = FramePoseTask(robot, "sole", "left_sole_link", gain=gain)
        expected = plain.compute_terms(robot, q, reference)
        assert terms.desired_rate[row] == expected.desired_rate[row]  # the same arithmetic
        np.testing.assert_array_equal(terms.jacobian, expected.jacobian)
