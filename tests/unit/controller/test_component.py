"""The controller component on scripted inboxes (deburring scenario, a hand-made plan)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, TypeVar

import msgspec
import numpy as np
import pinocchio as pin
import pytest

from bus_schemas import (
    Event,
    Header,
    JointCommand,
    JointState,
    Message,
    ObjectPose,
    ObjectPoses,
    Plan,
    PlanPart,
    Pose,
    Pose2D,
    SegmentActivation,
    TaskError,
    TaskErrors,
    encode,
)
from components.controller import (
    ControlSpace,
    LimitsConfig,
    Reference,
    RelativePoseTask,
    build_limit_tables,
)
from components.controller.component import ControllerComponent
from components.controller.component_config import ControllerComponentConfig
from components.runtime import ComponentError, Stepper, build_component
from components.trajectory import Trajectory, trajectory_to_msg

M = TypeVar("M")

SCENARIO = str(Path(__file__).resolve().parents[3] / "scenarios" / "deburring.toml")
TICK = 5_000_000  # 200 Hz
FRAME = 100_000_000  # 10 Hz camera
LATENCY = 100_000_000
BASE = (1.221, 0.233, 0.0)  # where the scenario's pre_drill posture faces hole h4
PARTS = (
    PlanPart(0.0, 1.0, "transit: free -> free", "transit"),
    PlanPart(1.0, 2.0, "approach: pregrasp -> grasp", "approach", "drill_tip", "part/h4", "part"),
    PlanPart(2.0, 3.0, "retreat: grasp -> pregrasp", "retreat", "drill_tip", "part/h4", "part"),
)


@pytest.fixture(scope="module")
def component() -> ControllerComponent:
    return ControllerComponent(ControllerComponentConfig(scenario=SCENARIO))


def _posture(component: ControllerComponent) -> np.ndarray:
    return np.array(component.scenario.robot.posture("pre_drill"))


def _plan(component: ControllerComponent, moving: bool = False) -> Plan:
    """Knots at 0..3 s on the pre_drill posture; `moving`: the arm sweeps a little."""
    robot = component.robot
    times = np.arange(4.0)
    arm = np.r_[0.0, np.ones(7), 0.0, 0.0] * (0.05 if moving else 0.0)  # torso, arm, head
    joints = _posture(component) + np.sin(times)[:, None] * arm
    q = np.stack([robot.compose_q(BASE, j) for j in joints])
    v = np.zeros((4, robot.model.nv))
    v[:, 3:] = np.cos(times)[:, None] * arm  # d/dt of the joints above
    trajectory = trajectory_to_msg(Trajectory(times, q, v), robot.spec.actuated_joints)
    return Plan(header=Header(0, 0, "planner"), request_id=1, trajectory=trajectory, parts=PARTS)


def _joint_state(component, t_ns, joints, base, names=None) -> JointState:
    names = names or component.robot.spec.actuated_joints
    order = dict(zip(component.robot.spec.actuated_joints, joints, strict=True))
    return JointState(
        header=Header(t_ns, t_ns // TICK, "sim"),
        names=tuple(names),
        positions_rad=tuple(float(order.get(n, 0.0)) for n in names),
        velocities_rad_s=(0.0,) * len(names),
        base_odometry=Pose2D(*map(float, base)),
    )


def _activation(t_ns, part=1, t_plan_s=1.5, **kw) -> SegmentActivation:
    kind = kw.pop("kind") if "kind" in kw else PARTS[part].kind if part >= 0 else ""
    return SegmentActivation(
        header=Header(t_ns, t_ns // TICK, "fsm"),
        part_index=part,
        kind=kind,
        t_plan_s=t_plan_s,
        **kw,
    )


def _seen_from(component, q_true: np.ndarray, stamp_ns: int) -> ObjectPoses:
    """What a perfect vision sees at the TRUE configuration: drill and part in the camera."""
    robot, scenario = component.robot, component.scenario
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q_true)
    T_world_cam = data.oMf[robot.model.getFrameId(scenario.camera.frame)].homogeneous
    T_world_tool = data.oMf[robot.model.getFrameId(scenario.tool.name)].homogeneous
    T_cam_world = np.linalg.inv(T_world_cam)
    objects = tuple(
        ObjectPose(name, Pose.from_matrix(T_cam_world @ T), 0.1, 1)
        for name, T in (
            (scenario.part.name, scenario.part.pose.matrix()),
            (scenario.tool.name, T_world_tool),
        )
    )
    return ObjectPoses(Header(stamp_ns, stamp_ns // FRAME, "vision"), "head", "optical", objects)


def _run(component, inboxes):
    """Step through (now_ns, inbox) pairs; returns the final state and the outputs per tick."""
    state = component.initial_state(0)
    outs = []
    for now_ns, inbox in inboxes:
        state, out = component.step(state, inbox, now_ns)
        outs.append(out)
    return state, outs


def _of(out: Sequence[Message], kind: type[M]) -> list[M]:
    return [m for m in out if isinstance(m, kind)]


def _errors(out: Sequence[Message]) -> dict[str, TaskError]:
    (errors,) = _of(out, TaskErrors)
    return {e.name: e for e in errors.tasks}


def _servo_inboxes(component, q_true, odometry, ticks, plan, images=True, t_plan_s=1.5, **kw):
    """Ticks from 100 ms on: joint state (odometry), activation, the vision result due."""
    joints = component.robot.split_q(q_true)[1]
    inboxes = []
    for k in range(ticks):
        now = LATENCY + k * TICK
        inbox: list[Message] = [plan] if k == 0 else []
        inbox += [
            _joint_state(component, now, joints, odometry),
            _activation(now, t_plan_s=t_plan_s, **kw),
        ]
        if images and (now - LATENCY) % FRAME == 0:
            inbox.append(_seen_from(component, q_true, now - LATENCY))
        inboxes.append((now, sorted(inbox, key=lambda m: m.header.stamp_ns)))
    return inboxes


def test_measured_relative_pose_ignores_the_base_odometry_error(component) -> None:
    robot = component.robot
    plan = _plan(component)
    q_ref = robot.compose_q(BASE, _posture(component))
    odometry = np.add(BASE, (0.05, 0.0, 0.0))  # the robot believes it is 5 cm ahead
    _, outs = _run(component, _servo_inboxes(component, q_ref, odometry, 3, plan))
    errors = _errors(outs[-1])
    tool = errors["gripper_in_handle"]
    assert tool.measured and tool.level == 1
    assert tool.linear_norm < 1e-9 and tool.angular_norm < 1e-9, tool
    assert abs(errors["base"].linear_norm - 0.05) < 1e-6  # the base task sees the odometry


def test_measured_error_is_the_true_relative_error(component) -> None:
    robot = component.robot
    plan = _plan(component)
    q_ref = robot.compose_q(BASE, _posture(component))
    q_true = pin.integrate(robot.model, q_ref, np.r_[0.0, 0.0, 0.0, 0.0, np.full(7, 0.02), 0, 0])
    odometry = np.add(BASE, (0.03, -0.04, 0.03))
    _, outs = _run(component, _servo_inboxes(component, q_true, odometry, 2, plan))
    tool = _errors(outs[-1])["gripper_in_handle"]
    hole = component.scenario.part.T_world_hole("h4")
    task = RelativePoseTask(robot, "truth", "drill_tip", T_world_target=hole)
    expected = task.compute_error(robot, q_true, Reference(q_ref, np.zeros(robot.model.nv)))
    assert np.linalg.norm(expected[:3]) > 0.005  # the arm really is off the plan
    np.testing.assert_allclose(tool.error, expected, atol=1e-9)


def test_measurement_is_propagated_from_the_image_time_to_now(component) -> None:
    robot, plan = component.robot, _plan(component)
    q_ref = robot.compose_q(BASE, _posture(component))
    arm_rate = np.r_[0.0, 0.0, 0.0, 0.0, np.full(7, 0.2), 0.0, 0.0]  # rad/s on every arm joint
    odometry = np.add(BASE, (0.05, -0.02, 0.02))
    inboxes = []
    for k in range(21):  # 0 .. 100 ms; the image of t = 0 is consumed at 100 ms
        now = k * TICK
        q_true = pin.integrate(robot.model, q_ref, arm_rate * now * 1e-9)
        inbox: list[Message] = [plan] if k == 0 else []
        inbox += [
            _joint_state(component, now, robot.split_q(q_true)[1], odometry),
            _activation(now),
        ]
        if now == LATENCY:
            inbox.append(_seen_from(component, pin.integrate(robot.model, q_ref, 0 * arm_rate), 0))
        inboxes.append((now, inbox))
    _, outs = _run(component, inboxes)
    task = RelativePoseTask(
        robot, "truth", "drill_tip", T_world_target=component.scenario.part.T_world_hole("h4")
    )
    expected = task.compute_error(robot, q_true, Reference(q_ref, np.zeros(robot.model.nv)))
    tool = _errors(outs[-1])["gripper_in_handle"]
    assert tool.measured and np.linalg.norm(expected[:3]) > 0.005  # it moved since the image
    np.testing.assert_allclose(tool.error, expected, atol=1e-9)


def test_measured_task_only_on_approach_parts_and_not_in_open_loop(component) -> None:
    robot, plan = component.robot, _plan(component)
    q_ref = robot.compose_q(BASE, _posture(component))
    cases: list[tuple[dict[str, Any], bool]] = [
        ({"part": 0, "t_plan_s": 0.5}, False),
        ({"part": 1}, True),
        ({"part": 2}, True),
        ({"part": 1, "open_loop": True}, False),
    ]
    for kw, expected in cases:
        _, outs = _run(component, _servo_inboxes(component, q_ref, BASE, 2, plan, **kw))
        errors = _errors(outs[-1])
        assert ("gripper_in_handle" in errors) is expected, kw
        assert {"base", "posture"} <= set(errors)
        assert all(e.measured == (n == "gripper_in_handle") for n, e in errors.items())
    open_loop = ControllerComponent(ControllerComponentConfig(scenario=SCENARIO, open_loop=True))
    _, outs = _run(open_loop, _servo_inboxes(open_loop, q_ref, BASE, 2, plan))
    assert "gripper_in_handle" not in _errors(outs[-1])


def test_zero_command_on_stop_and_without_an_active_part(component) -> None:
    robot, plan = component.robot, _plan(component)
    q = pin.integrate(robot.model, robot.compose_q(BASE, _posture(component)), np.full(13, 0.05))
    cases: tuple[dict[str, Any], ...] = ({"stop": True}, {"part": -1})
    for kw in cases:
        _, outs = _run(component, _servo_inboxes(component, q, BASE, 2, plan, **kw))
        (command,) = _of(outs[-1], JointCommand)
        assert set(command.velocities_rad_s) == {0.0}
        assert (command.base_linear_m_s, command.base_angular_rad_s) == (0.0, 0.0)
    _, outs = _run(component, _servo_inboxes(component, q, BASE, 2, plan))
    assert max(map(abs, _of(outs[-1], JointCommand)[0].velocities_rad_s)) > 1e-3  # it does move


def test_command_follows_the_joint_state_order_and_ignores_extra_joints(component) -> None:
    robot, plan = component.robot, _plan(component)
    names = ("wheel_left_joint", *reversed(robot.spec.actuated_joints))
    q = pin.integrate(robot.model, robot.compose_q(BASE, _posture(component)), np.full(13, 0.05))
    joints = robot.split_q(q)[1]
    inbox = [plan, _joint_state(component, 0, joints, BASE, names), _activation(0)]
    _, (out,) = _run(component, [(0, inbox)])
    (command,) = _of(out, JointCommand)
    assert command.names == names and command.velocities_rad_s[0] == 0.0
    inbox[1] = _joint_state(component, 0, joints, BASE)
    _, (reference,) = _run(component, [(0, inbox)])
    by_name = dict(zip(command.names, command.velocities_rad_s, strict=True))
    assert [by_name[n] for n in robot.spec.actuated_joints] == list(
        _of(reference, JointCommand)[0].velocities_rad_s
    )


def _random_inbox(component, rng, plan, now):
    robot = component.robot
    lo, hi = robot.model.lowerPositionLimit[4:], robot.model.upperPositionLimit[4:]
    joints = lo - 0.3 + rng.random(10) * (hi - lo + 0.6)  # some beyond the limits
    if rng.random() < 0.1:
        joints[rng.integers(10)] = rng.choice([np.nan, np.inf])
    base = rng.uniform(-3, 3, 3)
    kind = rng.choice(["transit", "approach", "retreat", "approach"])
    activation = _activation(
        now,
        part=int(rng.integers(-1, 4)),
        t_plan_s=rng.uniform(-1, 5),
        kind=str(kind),
        plan_rate=float(rng.uniform(-2, 3)),
        open_loop=bool(rng.random() < 0.2),
    )
    T = np.eye(4)
    T[:3, :3] = pin.rpy.rpyToMatrix(*rng.uniform(-np.pi, np.pi, 3))
    T[:3, 3] = rng.uniform(-2, 2, 3)
    seen = _seen_from(component, robot.compose_q(base, np.nan_to_num(joints)), now - LATENCY)
    garbage = ObjectPose("drill", Pose.from_matrix(T), 9.0, 1)
    odd = ObjectPoses(seen.header, "head", "optical", (garbage, seen.objects[0]))
    return [plan, _joint_state(component, now, joints, base), activation, odd]


def test_commands_stay_within_the_velocity_limits_on_random_inputs(component, rng) -> None:
    robot = component.robot
    tables = build_limit_tables(robot, ControlSpace.from_robot(robot), LimitsConfig())
    speed = tables.speed  # (v, ω, joints in spec order)
    plan = _plan(component, moving=True)
    state = component.initial_state(0)
    for k in range(60):
        now = LATENCY + k * TICK
        state, out = component.step(state, _random_inbox(component, rng, plan, now), now)
        (command,) = _of(out, JointCommand)
        u = np.r_[command.base_linear_m_s, command.base_angular_rad_s, command.velocities_rad_s]
        assert np.all(np.isfinite(u)) and np.all(np.abs(u) <= speed * (1 + 1e-12)), (k, u)


def test_invalid_input_gives_a_zero_command_and_one_event(component) -> None:
    robot, plan = component.robot, _plan(component)
    joints = robot.split_q(robot.compose_q(BASE, _posture(component)))[1].copy()
    joints[2] = np.nan
    inboxes = [
        (t, [plan, _joint_state(component, t, joints, BASE), _activation(t)])
        for t in (0, TICK, 2 * TICK)
    ]
    _, outs = _run(component, inboxes)
    for out in outs:
        assert set(_of(out, JointCommand)[0].velocities_rad_s) == {0.0}
    assert [[e.kind for e in _of(out, Event)] for out in outs] == [["invalid_input"], [], []]


def test_stale_measurement_drops_the_task_with_events_and_slows(component) -> None:
    robot, plan = component.robot, _plan(component)
    q = pin.integrate(robot.model, robot.compose_q(BASE, _posture(component)), np.full(13, 0.02))
    inboxes = _servo_inboxes(component, q, BASE, 185, plan)  # to 1.02 s, images each 100 ms
    blind = [
        (t, [m for m in inbox if not (isinstance(m, ObjectPoses) and 0.25e9 < t < 0.95e9)])
        for t, inbox in inboxes
    ]
    _, outs = _run(component, blind)
    kinds = [(t, e.kind) for (t, _), out in zip(blind, outs, strict=True) for e in _of(out, Event)]
    # last image seen stamped 0.1 s; lost once older than 0.35 s; back with the image of
    # 0.9 s, consumed at 1.0 s (the vision lag)
    assert kinds == [(455_000_000, "measurement_lost"), (1_000_000_000, "measurement_recovered")]
    lost = outs[(455_000_000 - LATENCY) // TICK]
    assert "gripper_in_handle" not in _errors(lost)
    assert "gripper_in_handle" in _errors(outs[-1])
    stop = ControllerComponent(
        ControllerComponentConfig(scenario=SCENARIO, on_measurement_loss="stop")
    )
    _, stop_outs = _run(stop, blind)
    slow_u = np.abs(_of(lost, JointCommand)[0].velocities_rad_s).max()
    stopped = _of(stop_outs[(455_000_000 - LATENCY) // TICK], JointCommand)[0]
    assert slow_u > 1e-4 and set(stopped.velocities_rad_s) == {0.0}


def test_same_inboxes_give_identical_bytes(component, rng) -> None:
    plan = _plan(component, moving=True)
    robot = component.robot
    q = pin.integrate(robot.model, robot.compose_q(BASE, _posture(component)), np.full(13, 0.03))
    inboxes = _servo_inboxes(component, q, BASE, 40, plan)
    later = [LATENCY + (40 + k) * TICK for k in range(20)]
    inboxes += [(t, _random_inbox(component, rng, plan, t)) for t in later]
    other = ControllerComponent(ControllerComponentConfig(scenario=SCENARIO))
    runs = []
    for c in (component, component, other):
        stepper, state, payloads = Stepper(c), c.initial_state(0), []
        for now, inbox in inboxes:
            result = stepper.run(state, [("x", m) for m in inbox], now)
            state = result.state
            payloads += [encode(m) for _, m in result.published]
        runs.append(payloads)
    assert len(runs[0]) >= 2 * len(inboxes)
    assert runs[0] == runs[1] == runs[2]


def test_plan_with_wrong_joints_is_rejected(component) -> None:
    plan = _plan(component)
    bad = msgspec.structs.replace(
        plan, trajectory=msgspec.structs.replace(plan.trajectory, joint_names=("a", "b"))
    )
    joints = component.robot.split_q(component.robot.compose_q(BASE, _posture(component)))[1]
    inbox = [bad, _joint_state(component, 0, joints, BASE), _activation(0)]
    state, (out,) = _run(component, [(0, inbox)])
    assert state.plan is None
    assert [e.kind for e in _of(out, Event)] == ["plan_rejected", "invalid_input"]


def test_config_from_cli_and_bad_config() -> None:
    built = build_component(
        "components.controller.component:ControllerComponent",
        {"scenario": SCENARIO, "on_measurement_loss": "stop", "gains": {"edge": 3.0}},
    )
    assert built.spec.period_ns == TICK
    assert built.spec.inputs["vision/object_poses"].period_ns == FRAME
    assert built.spec.inputs["vision/object_poses"].lag_ns == LATENCY
    with pytest.raises(ComponentError, match="max_measurement_age_ns"):
        build_component(
            "components.controller.component:ControllerComponent",
            {"scenario": SCENARIO, "max_measurement_age_ns": 50_000_000},
        )
