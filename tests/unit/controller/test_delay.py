"""Delay compensation of the vision measurement, and the explicit controller state."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from components.controller import (
    BaseTrajectoryTask,
    ControllerConfig,
    Measurement,
    PostureTask,
    Reference,
    RelativePoseTask,
    TaskController,
    compensate_delay,
    configuration_at,
    push_configuration,
)
from components.controller.delay import StampedConfiguration

from .helpers import homogeneous

FOLDED = [0.15, 0.2, -1.34, -0.2, 1.94, -1.57, 1.37, 0.0, 0.0, -0.3]
HOLE = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.3, 0.1), np.array([1.0, 0.2, 0.9]))
# world-side error: the part is 4 cm / 3 degrees away from where the robot thinks it is
L_WORLD = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, np.deg2rad(3.0)), np.array([0.04, -0.03, 0.0]))
TICK_NS = 10_000_000


def _trajectory(robot, t: float) -> tuple[np.ndarray, np.ndarray]:
    """A moving plan: base turning forward, arm joints sweeping."""
    v = np.zeros(robot.model.nv)
    v[0], v[2] = 0.2, 0.3
    v[4:11] = 0.4 * np.cos(np.arange(7) + t)
    q0 = robot.compose_q([0.0, 0.0, 0.0], FOLDED)
    return pin.integrate(robot.model, q0, v * t), v


def _task(robot) -> RelativePoseTask:
    return RelativePoseTask(
        robot, "tool_in_hole", "drill_tip", T_world_target=homogeneous(HOLE), measured=True
    )


def test_a_perfect_measurement_propagates_to_the_model_pose_now(tiago_robot) -> None:
    robot, task = tiago_robot, _task(tiago_robot)
    q_img, _ = _trajectory(robot, 0.0)
    q_now, _ = _trajectory(robot, 0.08)
    T_img = task.compute_model_pose(robot, q_img)
    T_now = compensate_delay(T_img, T_img, task.compute_model_pose(robot, q_now))
    np.testing.assert_allclose(
        T_now.homogeneous, task.compute_model_pose(robot, q_now).homogeneous, atol=1e-12
    )


def test_a_world_side_error_is_carried_exactly_and_the_other_order_is_not(tiago_robot) -> None:
    robot, task = tiago_robot, _task(tiago_robot)
    q_img, _ = _trajectory(robot, 0.0)
    q_now, _ = _trajectory(robot, 0.1)
    T_model_img = task.compute_model_pose(robot, q_img)
    T_model_now = task.compute_model_pose(robot, q_now)
    T_true_now = L_WORLD * T_model_now
    ours = compensate_delay(L_WORLD * T_model_img, T_model_img, T_model_now)
    np.testing.assert_allclose(ours.homogeneous, T_true_now.homogeneous, atol=1e-12)
    other = T_model_now * T_model_img.actInv(L_WORLD * T_model_img)
    assert np.linalg.norm(pin.log6(other.actInv(T_true_now)).vector[:3]) > 1e-3


def test_the_controller_uses_the_measurement_propagated_from_its_image_time(
    tiago_robot,
) -> None:
    robot, task = tiago_robot, _task(tiago_robot)
    levels = [[BaseTrajectoryTask(robot)], [task], [PostureTask(robot)]]
    controller = TaskController(robot, levels)
    state = controller.initial_state()
    qs = []
    for k in range(12):
        q, v = _trajectory(robot, 0.01 * k)  # the robot moves exactly along the plan
        qs.append(q)
        measurements = ()
        if k == 10:  # the image of tick 4 (plus half a tick) arrives now, 55 ms late
            q_image = pin.interpolate(robot.model, qs[4], qs[5], 0.5)
            T_seen = L_WORLD * task.compute_model_pose(robot, q_image)
            measurements = (Measurement(task.name, T_seen.homogeneous, 4 * TICK_NS + TICK_NS // 2),)
        state, command = controller.compute_command(
            state, q, Reference(q, v), measurements, now_ns=k * TICK_NS
        )
    held = state.measurements[0]
    np.testing.assert_allclose(held.q_image, q_image, atol=1e-12)
    error = next(e for e in command.errors if e.name == task.name)
    T_true_now = L_WORLD * task.compute_model_pose(robot, qs[-1])
    T_ref = task.compute_model_pose(robot, qs[-1])
    expected = pin.log6(T_true_now.actInv(T_ref)).vector
    assert error.source == "measured"
    np.testing.assert_allclose(error.error, expected, atol=1e-10)


def test_a_stale_measurement_is_dropped_for_the_model(tiago_robot) -> None:
    robot, task = tiago_robot, _task(tiago_robot)
    config = ControllerConfig(max_measurement_age_ns=50_000_000)
    controller = TaskController(robot, [[task]], config)
    q, v = _trajectory(robot, 0.0)
    seen = Measurement(task.name, (L_WORLD * task.compute_model_pose(robot, q)).homogeneous, 0)
    state, command = controller.compute_command(
        controller.initial_state(), q, Reference(q, v), (seen,), now_ns=0
    )
    assert command.errors[0].source == "measured"
    state, command = controller.compute_command(state, q, Reference(q, v), now_ns=60_000_000)
    assert command.errors[0].source == "model"
    np.testing.assert_allclose(command.errors[0].error, 0.0, atol=1e-12)


def test_compute_command_is_a_pure_function_of_state_and_inputs(tiago_robot) -> None:
    robot, task = tiago_robot, _task(tiago_robot)
    controller = TaskController(robot, [[BaseTrajectoryTask(robot)], [task], [PostureTask(robot)]])
    q, v = _trajectory(robot, 0.3)
    state = controller.initial_state()
    state, _ = controller.compute_command(state, q, Reference(q, v), now_ns=0)
    seen = (Measurement(task.name, (L_WORLD * task.compute_model_pose(robot, q)).homogeneous, 0),)
    q2, v2 = _trajectory(robot, 0.31)
    a_state, a = controller.compute_command(state, q2, Reference(q, v2), seen, now_ns=TICK_NS)
    b_state, b = controller.compute_command(state, q2, Reference(q, v2), seen, now_ns=TICK_NS)
    assert a_state == b_state and a.errors == b.errors
    np.testing.assert_array_equal(a.u, b.u)
    assert len(state.history) == 1 and state.measurements == ()  # the input state is unchanged


def test_history_keeps_the_horizon_and_interpolates(tiago_robot) -> None:
    robot = tiago_robot
    history: tuple[StampedConfiguration, ...] = ()
    for k in range(50):
        q, _ = _trajectory(robot, 0.01 * k)
        history = push_configuration(history, k * TICK_NS, q, keep_ns=100_000_000)
    assert len(history) == 11  # ticks 39..49: the last 100 ms
    assert history[0].stamp_ns == 39 * TICK_NS and history[-1].stamp_ns == 49 * TICK_NS
    q_mid = configuration_at(robot.model, history, 45 * TICK_NS + TICK_NS // 4)
    assert q_mid is not None
    expected = pin.interpolate(robot.model, np.array(history[6].q), np.array(history[7].q), 0.25)
    np.testing.assert_allclose(q_mid, expected, atol=1e-15)
