"""Talos stands on its own under gravity, holds a welded box while an arm moves, lets it go."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sapien

from components.robot_model import RobotModel, build_robot_model, talos_spec
from sim import groups
from sim.attachment import Attachment, attach, detach, grasp_error, within_grasp_tolerance
from sim.humanoid import SOLE_FRAMES, StandingScene, build_standing_scene, tilt_angle
from sim.poses import to_sapien

pytestmark = pytest.mark.sim
GRIPPER = "gripper_left_base_link"
BOX_HALF_M = 0.05
BOX_MASS_KG = 1.0


@pytest.fixture(scope="module")
def talos() -> RobotModel:
    return build_robot_model(talos_spec())


def _pose_change(T0: np.ndarray, T1: np.ndarray) -> tuple[float, float]:
    """(translation m, rotation rad) between two poses."""
    return grasp_error(T0, T1)


def _rigid_body(entity: sapien.Entity) -> sapien.physx.PhysxRigidDynamicComponent:
    body = entity.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
    assert isinstance(body, sapien.physx.PhysxRigidDynamicComponent)
    return body


def _hold_box(standing: StandingScene) -> tuple[sapien.Entity, Attachment]:
    """A 1 kg box welded 0.22 m beyond the left gripper base, along its approach axis."""
    T_box = standing.robot.link_pose(GRIPPER)
    T_box[:3, 3] += T_box[:3, :3] @ np.array([0.0, 0.0, -0.22])
    builder = standing.scene.create_actor_builder()
    builder.add_box_collision(half_size=(BOX_HALF_M,) * 3)
    builder.collision_groups = list(groups.FREE_GROUPS)
    builder.set_initial_pose(to_sapien(T_box))
    box = builder.build(name="box")
    _rigid_body(box).mass = BOX_MASS_KG
    return box, attach(box, standing.robot.links[GRIPPER])


def test_loads_with_the_urdf_mass_and_soles_on_the_floor(talos: RobotModel) -> None:
    standing = build_standing_scene(robot_model=talos)
    assert standing.robot.mass_kg == pytest.approx(90.27, abs=0.01)
    for sole in SOLE_FRAMES:
        assert abs(standing.robot.link_pose(sole)[2, 3]) < 1e-4


def test_stands_still_for_5_s_with_zero_command(talos: RobotModel) -> None:
    standing = build_standing_scene(robot_model=talos)
    T0 = standing.robot.root_pose()
    standing.step(5000)  # 5 s at 1 ms
    drift_m, turn_rad = _pose_change(T0, standing.robot.root_pose())
    assert drift_m < 0.005
    assert turn_rad < math.radians(0.5)
    for sole in SOLE_FRAMES:
        assert abs(standing.robot.link_pose(sole)[2, 3]) < 1e-3


def test_keeps_balance_and_the_box_while_an_arm_moves(talos: RobotModel) -> None:
    standing = build_standing_scene(robot_model=talos)
    robot = standing.robot
    box, held = _hold_box(standing)
    command = np.zeros(len(robot.joint_names))
    command[robot.joint_names.index("arm_left_1_joint")] = -0.5  # arm forward
    command[robot.joint_names.index("arm_left_4_joint")] = -0.8  # elbow bends
    q_start = robot.joint_positions()
    max_tilt, max_slip_m, max_slip_rad = 0.0, 0.0, 0.0
    for k in range(150):  # 1 s moving, then 0.5 s still; checked every 10 ms
        robot.set_velocity_command(command if k < 100 else np.zeros_like(command))
        standing.step(10)
        max_tilt = max(max_tilt, tilt_angle(robot.root_pose()))
        slip_m, slip_rad = grasp_error(held.relative_pose(), held.T_link_object)
        max_slip_m, max_slip_rad = max(max_slip_m, slip_m), max(max_slip_rad, slip_rad)
    moved = robot.joint_positions() - q_start
    assert moved[robot.joint_names.index("arm_left_4_joint")] == pytest.approx(-0.8, abs=0.02)
    assert max_tilt < math.radians(2.0)
    assert max_slip_m < 0.001
    assert max_slip_rad < math.radians(0.5)
    assert box.pose.p[2] > 0.5  # still up in the hand


def test_released_box_falls_away(talos: RobotModel) -> None:
    standing = build_standing_scene(robot_model=talos)
    box, held = _hold_box(standing)
    standing.step(100)
    z_held = float(box.pose.p[2])
    detach(held)
    body = _rigid_body(box)
    assert [list(s.get_collision_groups()) for s in body.collision_shapes] == [
        list(groups.FREE_GROUPS)
    ]
    standing.step(200)  # 0.2 s of free fall: 0.196 m
    assert z_held - float(box.pose.p[2]) > 0.15
    assert grasp_error(held.relative_pose(), held.T_link_object)[0] > 0.15
    assert tilt_angle(standing.robot.root_pose()) < math.radians(2.0)


def test_same_commands_give_the_same_motion(talos: RobotModel) -> None:
    runs = []
    for _ in range(2):
        standing = build_standing_scene(robot_model=talos)
        command = np.zeros(len(standing.robot.joint_names))
        command[standing.robot.joint_names.index("arm_left_4_joint")] = -0.5
        standing.robot.set_velocity_command(command)
        standing.step(300)
        runs.append((standing.robot.root_pose(), standing.robot.joint_positions()))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])


def test_grasp_tolerance_bounds_distance_and_angle() -> None:
    T_handle = np.eye(4)
    T_handle[:3, 3] = (0.5, 0.1, 0.8)
    near = T_handle.copy()
    near[:3, 3] += (0.006, 0.0, -0.008)  # 10 mm away
    c, s = math.cos(0.1), math.sin(0.1)
    turned = near.copy()
    turned[:3, :3] = T_handle[:3, :3] @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    assert grasp_error(turned, T_handle) == pytest.approx((0.010, 0.1))
    assert within_grasp_tolerance(turned, T_handle, 0.0101, 0.1001)
    assert not within_grasp_tolerance(turned, T_handle, 0.0099, 0.2)
    assert not within_grasp_tolerance(turned, T_handle, 0.02, 0.0999)
    assert within_grasp_tolerance(T_handle, T_handle, 0.0, 0.0)
