"""The controller component on the box flip: Talos standing, a synthetic plan, a kinematic world.

The world of these tests is the robot model with its left sole held by the ground: the joints
integrate the command, and the root moves so that the left sole stays where it is (what the
floor does to a standing robot). The right sole is free in that model, so it stays put only
if the controller keeps the legs consistent. Vision is perfect: the box's true pose (off its
nominal pose, as the table fault puts it) seen from the camera at the true configuration.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from bus_schemas import (
    GripperCommand,
    Header,
    JointCommand,
    JointState,
    Message,
    ObjectPose,
    ObjectPoses,
    Plan,
    PlanPart,
    Pose,
    RootEstimate,
    SegmentActivation,
    TaskErrors,
)
from components.controller.component import ControllerComponent
from components.controller.component_config import ControllerComponentConfig
from components.scenario.task import BoxFlipTask
from components.trajectory import Trajectory, trajectory_to_msg

ROOT = Path(__file__).resolve().parents[3]
BOX_FLIP = str(ROOT / "scenarios" / "box_flip.toml")
DEBURRING = str(ROOT / "scenarios" / "deburring.toml")
TICK = 5_000_000  # 200 Hz
FRAME = 100_000_000  # 10 Hz camera
LATENCY = 100_000_000
APPROACH_S = 2.0
GRASP = dict(gripper="left", handle="box/left", object="box", surface="table")


@pytest.fixture(scope="module")
def component() -> ControllerComponent:
    return ControllerComponent(ControllerComponentConfig(scenario=BOX_FLIP))


def _home(component: ControllerComponent) -> np.ndarray:
    """The scenario's home posture (half_sitting, head down) with the soles on the floor."""
    robot = component.robot
    q = robot.compose_q([0, 0, 0, 0, 0, 0, 1], component.scenario.robot.home)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    q[2] -= data.oMf[robot.frame_id("left_sole_link")].translation[2]
    return q


def _reached(component: ControllerComponent) -> np.ndarray:
    """Home with the left arm moved towards the box (shoulder and elbow)."""
    q = _home(component)
    names = component.robot.spec.actuated_joints
    for name, delta in (("arm_left_1_joint", -0.3), ("arm_left_2_joint", 0.2),
                        ("arm_left_4_joint", -0.4)):  # fmt: skip
        q[component.robot.actuated_q_index[names.index(name)]] += delta
    return q


def _plan(component: ControllerComponent, q0: np.ndarray, q1: np.ndarray, parts) -> Plan:
    """From q0 (at rest) to q1 (at rest) over the approach, then still."""
    trajectory = trajectory_to_msg(
        _trajectory(component, q0, q1), component.robot.spec.actuated_joints
    )
    return Plan(header=Header(0, 0, "planner"), request_id=1, trajectory=trajectory, parts=parts)


def _trajectory(component: ControllerComponent, q0: np.ndarray, q1: np.ndarray) -> Trajectory:
    times = np.array([0.0, APPROACH_S, 10.0])
    return Trajectory(times, np.stack([q0, q1, q1]), np.zeros((3, component.robot.model.nv)))


def _sensors(component: ControllerComponent, q: np.ndarray, now: int) -> list:
    robot = component.robot
    root, joints = robot.split_q(q)
    names = robot.spec.actuated_joints
    return [
        JointState(Header(now, now // TICK, "sim"), names, tuple(joints.tolist()),
                   (0.0,) * len(names)),
        RootEstimate(Header(now, now // TICK, "sim"), "base_link",
                     Pose(tuple(root[:3].tolist()), tuple(root[3:].tolist())),
                     (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
    ]  # fmt: skip


def _box_flip_task(component: ControllerComponent) -> BoxFlipTask:
    task = component.scenario.task
    assert isinstance(task, BoxFlipTask)
    return task


def _box_offset(component: ControllerComponent, dx: float, dyaw: float) -> np.ndarray:
    T = _box_flip_task(component).box.pose.matrix()
    c, s = np.cos(dyaw), np.sin(dyaw)
    T[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ T[:3, :3]
    T[0, 3] += dx
    return T


def _seen(component: ControllerComponent, q: np.ndarray, T_world_box, stamp_ns: int):
    robot = component.robot
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    T_cam_world = np.linalg.inv(
        data.oMf[robot.frame_id(component.scenario.camera.frame)].homogeneous
    )
    task = _box_flip_task(component)
    objects = tuple(
        ObjectPose(name, Pose.from_matrix(T_cam_world @ T), 0.1, 1)
        for name, T in (
            (task.box.name, T_world_box),
            (task.surface.name, task.surface.pose.matrix()),
            # the grippers, seen by their tags where the kinematics put them
            *(
                (t.link, data.oMf[robot.frame_id(t.link)].homogeneous)
                for t in component.scenario.robot.tagged_links
            ),
        )
    )
    return ObjectPoses(Header(stamp_ns, stamp_ns // FRAME, "vision"), "head", "optical", objects)


def _left_sole_fixed(component: ControllerComponent, q: np.ndarray, u: np.ndarray) -> np.ndarray:
    """v = (root twist, u) with the left sole's velocity zero (the floor holds it)."""
    model, data = component.robot.model, component.robot.model.createData()
    J = pin.computeFrameJacobian(model, data, q, component.robot.frame_id("left_sole_link"))
    v = np.zeros(model.nv)
    v[6:] = u
    v[:6] = np.linalg.solve(J[:, :6], -J[:, 6:] @ u)
    return v


def _frame(component, q, name) -> pin.SE3:
    data = component.robot.model.createData()
    pin.framesForwardKinematics(component.robot.model, data, q)
    return data.oMf[component.robot.frame_id(name)].copy()


def _com_xy(component, q) -> np.ndarray:
    return pin.centerOfMass(component.robot.model, component.robot.model.createData(), q)[:2]


def _errors(out) -> dict:
    (errors,) = [m for m in out if isinstance(m, TaskErrors)]
    return {e.name: e for e in errors.tasks}


def _closed_loop(component, plan, q, T_world_box, ticks, t_plan_of):
    """Run `ticks` ticks on the kinematic world; per tick (q, outputs)."""
    state, history, images = component.initial_state(0), [], {}
    for k in range(ticks):
        now = k * TICK
        images[now] = q
        t_plan = t_plan_of(now)
        inbox: list[Message] = [plan] if k == 0 else []
        inbox += _sensors(component, q, now)
        inbox.append(SegmentActivation(Header(now, k, "fsm"), 0, "approach", t_plan,
                                       plan_rate=1.0 if t_plan < APPROACH_S else 0.0))  # fmt: skip
        if now >= LATENCY and (now - LATENCY) % FRAME == 0:
            inbox.append(_seen(component, images[now - LATENCY], T_world_box, now - LATENCY))
        state, out = component.step(state, inbox, now)
        history.append((q, out))
        (command,) = [m for m in out if isinstance(m, JointCommand)]
        u = np.array(command.velocities_rad_s)
        q = pin.integrate(component.robot.model, q, _left_sole_fixed(component, q, u) * TICK * 1e-9)
    return history


def test_box_flip_component_has_the_humanoid_inputs_and_the_gripper_output(component) -> None:
    assert component.robot.model.nv == 38 and component.free_flyer
    assert component.spec.inputs["sim/root_estimate"] == ("barrier", component.spec.period_ns, 0)
    assert "controller/gripper" in component.spec.outputs
    tiago = ControllerComponent(ControllerComponentConfig(scenario=DEBURRING))
    assert "sim/root_estimate" not in tiago.spec.inputs  # Tiago's inputs stay as they were
    assert "controller/gripper" not in tiago.spec.outputs


def test_holding_half_sitting_with_zero_error_commands_nothing(component) -> None:
    q = _home(component)
    parts = (PlanPart(0.0, APPROACH_S, "approach", "approach", **GRASP),)
    plan = _plan(component, q, q, parts)
    T_box = _box_flip_task(component).box.pose.matrix()
    history = _closed_loop(component, plan, q, T_box, 30, lambda now: 0.0)
    _, out = history[-1]
    (command,) = [m for m in out if isinstance(m, JointCommand)]
    assert command.base_linear_m_s == 0.0 and command.base_angular_rad_s == 0.0
    assert np.max(np.abs(command.velocities_rad_s)) < 1e-9
    errors = _errors(out)
    assert {"foot_left_sole_link", "foot_right_sole_link", "com", "gripper_in_handle",
            "posture"} <= set(errors)  # fmt: skip
    assert errors["gripper_in_handle"].measured
    for name in ("foot_left_sole_link", "foot_right_sole_link", "com", "gripper_in_handle"):
        assert errors[name].linear_norm < 1e-9 and errors[name].angular_norm < 1e-9, name


def test_approach_servos_the_gripper_on_the_seen_box_with_feet_and_com_held(component) -> None:
    q0, q1 = _home(component), _reached(component)
    parts = (PlanPart(0.0, APPROACH_S, "approach", "approach", **GRASP),)
    plan = _plan(component, q0, q1, parts)
    T_box = _box_offset(component, 0.015, np.radians(2.0))  # the table's fault moved it
    ticks = int((APPROACH_S + 1.5) / (TICK * 1e-9))
    history = _closed_loop(component, plan, q0, T_box, ticks,
                           lambda now: min(now * 1e-9, APPROACH_S))  # fmt: skip
    right0 = _frame(component, q0, "right_sole_link")
    left0 = _frame(component, q0, "left_sole_link")
    limit = component.robot.model.velocityLimit[6:]
    measured = []
    trajectory = _trajectory(component, q0, q1)
    for k, (q, out) in enumerate(history):
        (command,) = [m for m in out if isinstance(m, JointCommand)]
        assert np.all(np.abs(command.velocities_rad_s) <= limit + 1e-12)
        for sole, start in (("right_sole_link", right0), ("left_sole_link", left0)):
            drift = pin.log6(start.actInv(_frame(component, q, sole))).vector
            assert np.linalg.norm(drift) < 1e-4, (k, sole, drift)
        t_plan = min(k * TICK * 1e-9, APPROACH_S)
        q_ref = trajectory.evaluate(component.robot.model, t_plan).q
        assert np.linalg.norm(_com_xy(component, q) - _com_xy(component, q_ref)) < 1e-3, k
        errors = _errors(out)
        assert errors["com"].linear_norm < 1e-3
        gripper = errors.get("gripper_in_handle")  # none before the first image
        if gripper is not None and gripper.measured:
            measured.append(gripper)
    first, last = measured[0], measured[-1]
    assert first.linear_norm > 0.01  # the box's offset
    assert last.linear_norm < 0.1 * first.linear_norm and last.linear_norm < 2e-3
    assert last.angular_norm < 0.01
    norms = [m.linear_norm for m in measured]
    assert all(b <= a + 1e-4 for a, b in zip(norms[::20], norms[20::20], strict=False))


def _gripper_run(component, parts, activations):
    """Hold home under a plan of `parts`; activations (part, t_plan_s, stop) per tick."""
    q = _home(component)
    plan = _plan(component, q, q, parts)
    T_box = _box_flip_task(component).box.pose.matrix()
    state, commands = component.initial_state(0), []
    for k, (part, t_plan, stop) in enumerate(activations):
        now = k * TICK
        kind = parts[part].kind if part >= 0 else ""
        inbox: list[Message] = [plan] if k == 0 else []
        inbox += _sensors(component, q, now)
        inbox.append(SegmentActivation(Header(now, k, "fsm"), part, kind, t_plan, stop=stop))
        if k == 0:
            inbox.append(_seen(component, q, T_box, 0))
        state, out = component.step(state, inbox, now)
        grippers = [m for m in out if isinstance(m, GripperCommand)]
        assert grippers, f"tick {k}: no gripper message (the simulator waits for one per tick)"
        commands += [(k, m) for m in grippers if m.gripper]  # "": nothing to do this tick
    return commands


def test_gripper_closes_after_a_completed_approach_and_opens_after_a_place(component) -> None:
    parts = (
        PlanPart(0.0, 1.0, "approach", "approach", **GRASP),
        PlanPart(1.0, 2.0, "lift", "lift", **GRASP),
        PlanPart(2.0, 3.0, "place", "place", **GRASP),
        PlanPart(3.0, 4.0, "retreat", "retreat", **GRASP),
    )
    ticks = [(0, 0.5, False), (0, 1.0, False), (0, 1.0, False), (1, 1.0, False),
             (1, 2.0, False), (2, 2.0, False), (2, 3.0, False), (3, 3.0, False)]  # fmt: skip
    commands = _gripper_run(component, parts, ticks)
    assert [(k, c.gripper, c.close, c.handle) for k, c in commands] == [
        (3, "left", True, "box/left"),
        (7, "left", False, "box/left"),
    ]


def test_gripper_stays_on_an_approach_left_before_its_end_or_a_stop(component) -> None:
    parts = (
        PlanPart(0.0, 1.0, "approach", "approach", **GRASP),
        PlanPart(1.0, 2.0, "lift", "lift", **GRASP),
    )
    # retreating along the part (t back to 0.5), then the run fails: no grasp
    ticks = [(0, 1.0, False), (0, 0.5, False), (-1, 0.5, True), (-1, 0.5, True)]
    assert _gripper_run(component, parts, ticks) == []
    ticks = [(0, 1.0, False), (-1, 1.0, True)]  # settled, then failed (not the next part)
    assert _gripper_run(component, parts, ticks) == []
