"""The task controller in closed loop on the kinematic model (q ← integrate(q, v dt))."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from components.controller import (
    BaseTrajectoryTask,
    ComTask,
    ControllerConfig,
    FramePoseTask,
    HqpConfig,
    HqpLevel,
    LimitsConfig,
    Measurement,
    PostureTask,
    Reference,
    RelativePoseTask,
    TaskController,
    build_limit_tables,
    compute_command_bounds,
    solve_hqp,
)
from components.controller.limits import Bounds

from .helpers import homogeneous, random_configuration

DT = 0.01
FOLDED = [0.15, 0.2, -1.34, -0.2, 1.94, -1.57, 1.37, 0.0, 0.0, -0.3]  # torso, arm 1-7, head


def _simulate(controller, q, reference, steps, dt=DT):
    """Closed loop; `reference` is a Reference or a function of the time in s."""
    state = controller.initial_state()
    command = None
    for k in range(steps):
        ref = reference(k * dt) if callable(reference) else reference
        state, command = controller.compute_command(state, q, ref, now_ns=k * 10_000_000)
        q = pin.integrate(controller.robot.model, q, command.v * dt)
    assert command is not None, "no step simulated"
    return q, command


def _errors(command) -> dict[str, float]:
    return {e.name: float(np.linalg.norm(e.error)) for e in command.errors}


def test_compatible_tasks_all_converge(tiago_robot) -> None:
    robot = tiago_robot
    q_goal = robot.compose_q([1.0, 0.5, 0.3], FOLDED)
    levels = [
        [BaseTrajectoryTask(robot, gain=2.0)],
        [FramePoseTask(robot, "tool", "drill_tip", gain=3.0)],
        [PostureTask(robot, gain=2.0)],
    ]
    controller = TaskController(robot, levels)
    # base 10 cm behind along its heading (a differential drive cannot fix a lateral error
    # without moving forward: see the next test), arm away from the plan
    for root in ([1.0 - 0.1 * np.cos(0.3), 0.5 - 0.1 * np.sin(0.3), 0.3], [1.0, 0.5, 0.1]):
        q0 = robot.compose_q(root, np.add(FOLDED, 0.1))
        _q, command = _simulate(controller, q0, Reference(q_goal, np.zeros(robot.model.nv)), 400)
        assert command.status == "ok"
        assert max(_errors(command).values()) < 1e-3, _errors(command)


def test_base_corrects_a_lateral_error_through_its_heading_when_moving(tiago_robot) -> None:
    robot = tiago_robot
    speed = 0.3

    def reference(t: float) -> Reference:
        v = np.zeros(13)
        v[0] = speed
        return Reference(robot.compose_q([speed * t, 0.0, 0.0], FOLDED), v)

    controller = TaskController(robot, [[BaseTrajectoryTask(robot)], [PostureTask(robot)]])
    q0 = robot.compose_q([0.0, 0.05, 0.0], FOLDED)  # 5 cm to the left of the path
    _q, command = _simulate(controller, q0, reference, 1000)
    base = next(e for e in command.errors if e.name == "base")
    assert base.linear_norm < 1e-3 and base.angular_norm < 1e-3, base


def test_incompatible_targets_the_higher_priority_wins(tiago_robot) -> None:
    """One frame, two targets 5 cm apart: the first is reached, the second is left at 5 cm."""
    robot = tiago_robot
    q_goal = robot.compose_q([0.0, 0.0, 0.0], FOLDED)
    probe = RelativePoseTask(robot, "probe", "drill_tip")
    T_a = probe.compute_model_pose(robot, q_goal)
    T_b = pin.SE3(np.eye(3), np.array([0.05, 0.0, 0.0])) * T_a
    levels = [
        [BaseTrajectoryTask(robot)],
        [_HeldPose(robot, T_a, "tool_a")],
        [_HeldPose(robot, T_b, "tool_b")],
        [PostureTask(robot, gain=1.0)],
    ]
    controller = TaskController(robot, levels)
    q0 = robot.compose_q([0.0, 0.0, 0.0], np.add(FOLDED, 0.05))
    _q, command = _simulate(controller, q0, Reference(q_goal, np.zeros(robot.model.nv)), 400)
    errors = _errors(command)
    assert errors["tool_a"] < 1e-4
    assert abs(errors["tool_b"] - 0.05) < 1e-4


def test_lower_priority_is_minimised_in_the_null_space_of_the_higher(tiago_robot) -> None:
    robot = tiago_robot
    q_tool = robot.compose_q([0.0, 0.0, 0.0], FOLDED)
    target = RelativePoseTask(robot, "probe", "drill_tip").compute_model_pose(robot, q_tool)
    posture = PostureTask(robot, gain=3.0)
    controller = TaskController(
        robot, [[BaseTrajectoryTask(robot)], [_HeldPose(robot, target)], [posture]]
    )
    # the posture reference differs from q_tool: it cannot be met while the tool is held
    offset = [0, 0.3, -0.2, 0.2, 0, 0, 0, 0, 0, 0]
    q_posture = robot.compose_q([0.0, 0.0, 0.0], np.add(FOLDED, offset))
    q, command = _simulate(controller, q_tool, Reference(q_posture, np.zeros(robot.model.nv)), 600)
    errors = _errors(command)
    assert errors["held"] < 1e-4 and errors["posture"] > 0.05
    # stationarity: no motion allowed by the higher levels reduces the posture error
    reference = Reference(q_posture, np.zeros(robot.model.nv))
    A_high = np.vstack(
        [
            controller.space.restrict(t.compute_jacobian(robot, q, reference))
            for level in controller.levels[:2]
            for t in level
        ]
    )
    _, s, Vt = np.linalg.svd(A_high)
    Z = Vt[int(np.sum(s > 1e-6)) :].T
    J_post = controller.space.restrict(posture.compute_jacobian(robot, q, reference))
    e_post = posture.compute_error(robot, q, reference)
    assert np.linalg.norm(Z.T @ J_post.T @ e_post) < 1e-4 * np.linalg.norm(e_post)


class _HeldPose(RelativePoseTask):
    """The drill tip held at a fixed world pose, whatever the plan says."""

    def __init__(self, robot, target: pin.SE3, name: str = "held") -> None:
        super().__init__(robot, name, "drill_tip", gain=3.0)
        self._target = target

    def compute_terms(self, robot, q, reference):
        from components.controller.tasks.se3_error import compute_se3_error
        from components.controller.tasks.task import TaskTerms

        T, J = self._model_pose_and_jacobian(robot, q)
        terms = compute_se3_error(T, self._target, J, np.zeros(6))
        return TaskTerms(terms.error, terms.jacobian, -self.gain * terms.error)


def test_command_stays_inside_the_bounds_whatever_the_inputs(tiago_robot, rng) -> None:
    robot = tiago_robot
    config = ControllerConfig(limits=LimitsConfig(joint_velocity_scale=0.5))
    levels = [
        [BaseTrajectoryTask(robot, gain=50.0)],
        [FramePoseTask(robot, "tool", "drill_tip", gain=50.0)],
        [PostureTask(robot, gain=50.0)],
    ]
    controller = TaskController(robot, levels, config)
    tables = build_limit_tables(robot, controller.space, config.limits)
    state = controller.initial_state()
    for k in range(60):
        q = random_configuration(robot, rng)
        if k % 3 == 0:  # a joint pushed past its limit
            q[5] = robot.model.upperPositionLimit[5] + 0.05
        reference = Reference(random_configuration(robot, rng), 5.0 * rng.standard_normal(13))
        state, command = controller.compute_command(state, q, reference, now_ns=k)
        lower, upper = compute_command_bounds(tables, q, config.limits)
        assert np.all(command.u >= lower) and np.all(command.u <= upper)
        assert np.all(np.abs(command.joint_velocities) <= 0.5 * robot.model.velocityLimit[3:])
        assert abs(command.base_twist[0]) <= 0.5 and abs(command.base_twist[1]) <= 1.0
        assert command.v[1] == 0.0  # the differential drive never slides sideways


def test_joint_limits_are_never_crossed_in_closed_loop(tiago_robot) -> None:
    robot = tiago_robot
    controller = TaskController(
        robot, [[BaseTrajectoryTask(robot)], [PostureTask(robot, gain=5.0)]]
    )
    q_beyond = robot.compose_q([0, 0, 0], FOLDED)
    q_beyond[list(robot.actuated_q_index)] = robot.model.upperPositionLimit[4:] + 1.0
    q = robot.compose_q([0, 0, 0], FOLDED)
    state = controller.initial_state()
    for k in range(300):
        state, command = controller.compute_command(
            state, q, Reference(q_beyond, np.zeros(13)), now_ns=k
        )
        q = pin.integrate(robot.model, q, command.v * DT)
        assert np.all(q[4:] <= robot.model.upperPositionLimit[4:] + 1e-12)
    # it got to the limit (minus the margin) and stopped there
    np.testing.assert_allclose(q[4:], robot.model.upperPositionLimit[4:] - 0.01, atol=2e-3)


def test_singular_task_does_not_blow_up(tiago_robot) -> None:
    robot = tiago_robot
    q_stretched = robot.compose_q([0, 0, 0], [0.2, 0, 0, 0, 0, 0, 0, 0, 0, 0])
    tool = FramePoseTask(robot, "tool", "drill_tip", gain=2.0)
    T_far = tool.compute_model_pose(robot, q_stretched) * pin.SE3(np.eye(3), np.array([0.2, 0, 0]))
    held = _HeldPose(robot, T_far)  # 20 cm beyond reach, along the stretched arm
    reference = Reference(q_stretched, np.zeros(13))
    terms = held.compute_terms(robot, q_stretched, reference)
    space = TaskController(robot, [[held]]).space
    level = HqpLevel(space.restrict(terms.jacobian), terms.desired_rate)
    unbounded = Bounds(np.full(space.nu, -np.inf), np.full(space.nu, np.inf))
    u = solve_hqp([level], unbounded, HqpConfig(damping=1e-2)).u
    assert np.all(np.isfinite(u)) and np.linalg.norm(u) < 10.0
    controller = TaskController(robot, [[BaseTrajectoryTask(robot)], [held], [PostureTask(robot)]])
    q, command = _simulate(controller, q_stretched, reference, 200)
    assert np.all(np.isfinite(q)) and command.status == "ok"
    assert _errors(command)["held"] < np.linalg.norm(terms.error) + 1e-9


def test_following_the_plan_commands_the_plan_velocity(tiago_robot, rng) -> None:
    robot = tiago_robot
    hole = homogeneous(pin.SE3(np.eye(3), np.array([1.0, 0.2, 0.9])))
    levels = [
        [BaseTrajectoryTask(robot)],
        [RelativePoseTask(robot, "tool", "drill_tip", T_world_target=hole, measured=True)],
        [PostureTask(robot)],
    ]
    controller = TaskController(robot, levels, ControllerConfig(hqp=HqpConfig(damping=0.0)))
    for _ in range(10):
        joints = np.clip(
            np.add(FOLDED, 0.2 * rng.standard_normal(10)),
            robot.model.lowerPositionLimit[4:] + 0.05,
            robot.model.upperPositionLimit[4:] - 0.05,
        )  # away from the position limits, so that no bound is active
        q_ref = robot.compose_q([0.2, 0.1, 0.4], joints)
        v_ref = np.zeros(13)
        v_ref[[0, 2]] = 0.1, -0.2
        v_ref[3:] = 0.02 * rng.standard_normal(10)
        _, command = controller.compute_command(
            controller.initial_state(), q_ref, Reference(q_ref, v_ref)
        )
        np.testing.assert_allclose(command.v, v_ref, atol=1e-8)


def test_humanoid_feet_com_and_posture_converge(talos_robot, rng) -> None:
    robot = talos_robot
    q_ref = pin.neutral(robot.model)
    q_ref[2] = 1.0
    lo, hi = robot.model.lowerPositionLimit[7:], robot.model.upperPositionLimit[7:]
    q_ref[7:] = np.clip(q_ref[7:], lo + 0.1, hi - 0.1)  # away from the limits (knees)
    levels = [
        [
            FramePoseTask(robot, "left", "left_sole_link", gain=5.0),
            FramePoseTask(robot, "right", "right_sole_link", gain=5.0),
            ComTask(robot, gain=5.0),
        ],
        [PostureTask(robot, gain=5.0)],
    ]
    controller = TaskController(robot, levels)
    q0 = pin.integrate(robot.model, q_ref, 0.05 * rng.standard_normal(robot.model.nv))
    _q, command = _simulate(controller, q0, Reference(q_ref, np.zeros(robot.model.nv)), 300)
    assert max(_errors(command).values()) < 1e-4, _errors(command)


def test_non_finite_input_gives_a_zero_command(tiago_robot) -> None:
    robot = tiago_robot
    controller = TaskController(robot, [[PostureTask(robot)]])
    q = robot.compose_q([0, 0, 0], FOLDED)
    q[6] = np.nan
    state, command = controller.compute_command(
        controller.initial_state(), q, Reference(q, np.zeros(13))
    )
    assert command.status == "invalid_input" and not np.any(command.u)
    assert state == controller.initial_state()


def test_caches_never_change_a_command(tiago_robot, rng) -> None:
    """A controller that already ran other ticks (QPs, measurements) answers as a fresh one."""
    robot = tiago_robot
    config = ControllerConfig(limits=LimitsConfig(joint_velocity_scale=0.05))  # QPs everywhere
    tool = RelativePoseTask(robot, "tool", "drill_tip", measured=True, gain=3.0)
    levels = [[BaseTrajectoryTask(robot)], [tool], [PostureTask(robot)]]
    used = TaskController(robot, levels, config)
    state = used.initial_state()
    for k in range(12):
        q = random_configuration(robot, rng)
        # a new image every other tick: in between, the held measurement's cached form is used
        seen = (Measurement(tool.name, homogeneous(tool.compute_model_pose(robot, q)), k),)
        seen = seen if k % 2 == 0 else ()
        reference = Reference(random_configuration(robot, rng), rng.standard_normal(13))
        before = state
        state, command = used.compute_command(state, q, reference, seen, now_ns=k)
        _, fresh = TaskController(robot, levels, config).compute_command(
            before, q, reference, seen, now_ns=k
        )
        assert all(e.source == "measured" for e in command.errors if e.name == tool.name)
        assert command.qp_solves > 0 and command.errors == fresh.errors
        np.testing.assert_array_equal(command.u, fresh.u)
