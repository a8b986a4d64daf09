"""Talos stands at the table with the box on it, sees their tags, grasps within tolerance."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from components.robot_model import RobotModel, build_robot_model
from components.scenario import Faults, Scenario, load_scenario
from components.scenario.task import BoxFlipTask
from sim.attachment import grasp_error
from sim.box_flip_world import GRASP_ANGLE_TOLERANCE_RAD, BoxFlipWorld, raised_above_surface
from sim.faults import sample_box_flip_faults
from sim.tags import tag_dictionary

pytestmark = pytest.mark.sim
BOX_FLIP = Path(__file__).resolve().parents[2] / "scenarios" / "box_flip.toml"
GRIPPER = "gripper_left_base_link"


@pytest.fixture(scope="module")
def box_flip() -> Scenario:
    return load_scenario(BOX_FLIP)


@pytest.fixture(scope="module")
def talos(box_flip: Scenario) -> RobotModel:
    return build_robot_model(box_flip.robot_spec())


def _world(scenario: Scenario, talos: RobotModel, seed: int = 0, **kw: object) -> BoxFlipWorld:
    return BoxFlipWorld(scenario, seed, robot_model=talos, **{"render": False, **kw})


def _task(scenario: Scenario) -> BoxFlipTask:
    task = scenario.task
    assert isinstance(task, BoxFlipTask)
    return task


def _turn(axis: int, angle_rad: float) -> np.ndarray:
    """A 4x4 rotation about x (0), y (1) or z (2)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    i, j = [k for k in range(3) if k != axis]
    T = np.eye(4)
    T[i, i], T[i, j], T[j, i], T[j, j] = c, -s, s, c
    return T


def test_box_rests_on_the_table_and_the_robot_stands(box_flip: Scenario, talos: RobotModel) -> None:
    world = _world(box_flip, talos, seed=1)
    np.testing.assert_allclose(world.robot.joint_positions(), box_flip.robot.home, atol=1e-6)
    assert box_flip.robot.tagged_links  # the grippers' tags are visuals: they weigh nothing
    assert world.robot.mass_kg == pytest.approx(90.27, abs=0.01)
    T_table, T_box = world.T_world_surface(), world.T_world_box()
    # Lying on the table's top face (within the float32 of a SAPIEN pose).
    task = _task(box_flip)
    top = (np.linalg.inv(T_table) @ T_box)[2, 3] - task.box.size_m[2] / 2
    assert top == pytest.approx(task.surface.top_z_m, abs=1e-5)
    T_root = world.T_world_root()
    world.step(1000)  # 1 s
    assert np.linalg.norm(world.T_world_box()[:3, 3] - T_box[:3, 3]) < 0.002
    assert grasp_error(world.T_world_box(), T_box)[1] < math.radians(0.5)
    assert np.linalg.norm(world.T_world_root()[:3, 3] - T_root[:3, 3]) < 0.005
    assert world.root_tilt_rad() < math.radians(0.5)
    world.close()


def test_head_camera_sees_the_table_and_box_tags(box_flip: Scenario, talos: RobotModel) -> None:
    world = _world(box_flip, talos, render=True, image_size=(480, 360))
    world.step()
    image = world.render_true()
    world.close()
    assert image.shape == (360, 480, 3)
    detector = cv2.aruco.ArucoDetector(tag_dictionary(), cv2.aruco.DetectorParameters())
    _, ids, _ = detector.detectMarkers(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY))
    found = set() if ids is None else {int(i) for i in ids.ravel()}
    assert {30, 31} <= found, f"table tags missing; found {sorted(found)}"
    assert {20, 22} <= found, f"box tags missing; found {sorted(found)}"


def test_table_pose_fault_is_bounded_and_seeded(box_flip: Scenario, talos: RobotModel) -> None:
    fault = box_flip.faults.surface_pose
    offsets = [sample_box_flip_faults(box_flip, seed).surface_offset for seed in range(100)]
    assert all(math.hypot(dx, dy) <= fault.translation_m for dx, dy, _ in offsets)
    assert all(abs(dyaw) <= math.radians(fault.yaw_deg) for _, _, dyaw in offsets)
    assert max(math.hypot(dx, dy) for dx, dy, _ in offsets) > 0.9 * fault.translation_m
    assert sample_box_flip_faults(box_flip, 7) == sample_box_flip_faults(box_flip, 7)
    nominal = _task(box_flip).surface.pose.matrix()
    poses = [_world(box_flip, talos, seed).T_world_surface() for seed in (3, 4)]
    for T, seed in zip(poses, (3, 4), strict=True):
        dx, dy, dyaw = sample_box_flip_faults(box_flip, seed).surface_offset
        np.testing.assert_allclose(T[:3, 3] - nominal[:3, 3], (dx, dy, 0.0), atol=1e-6)
        assert math.atan2(T[1, 0], T[0, 0]) == pytest.approx(dyaw, abs=1e-6)
    assert np.linalg.norm(poses[0][:3, 3] - poses[1][:3, 3]) > 1e-3
    clean = dataclasses.replace(box_flip, faults=Faults())
    np.testing.assert_allclose(_world(clean, talos).T_world_surface(), nominal, atol=1e-6)


def _put_handle_at_gripper(world: BoxFlipWorld, T_grasp_handle: np.ndarray) -> None:
    T_box_handle = world.task.box.handle("left").pose.matrix()
    world.set_box_pose(world.T_world_grasp(GRIPPER) @ T_grasp_handle @ np.linalg.inv(T_box_handle))


def test_grasp_closes_only_within_tolerance(box_flip: Scenario, talos: RobotModel) -> None:
    world = _world(box_flip, talos)
    clearance = _task(box_flip).box.handle("left").clearance_m
    too_far = np.eye(4)
    too_far[:3, 3] = (0.0, 1.2 * clearance, 0.0)
    too_turned = _turn(2, 1.2 * GRASP_ANGLE_TOLERANCE_RAD)
    for T_grasp_handle in (too_far, too_turned):
        _put_handle_at_gripper(world, T_grasp_handle)
        assert not world.close_gripper(GRIPPER, "left")
        assert world.held is None
    inside = _turn(0, 0.8 * GRASP_ANGLE_TOLERANCE_RAD)
    inside[:3, 3] = (0.8 * clearance, 0.0, 0.0)
    _put_handle_at_gripper(world, inside)
    assert world.close_gripper(GRIPPER, "left")
    world.close()


def test_held_box_follows_the_gripper_with_the_slip(box_flip: Scenario, talos: RobotModel) -> None:
    world = _world(box_flip, talos, seed=5)
    T_slip = np.array(world.box_faults.T_slip)
    slip_m, slip_rad = grasp_error(T_slip, np.eye(4))
    assert 0.0 < slip_m <= box_flip.faults.object_slip.translation_m
    assert 0.0 < slip_rad <= math.radians(box_flip.faults.object_slip.rotation_deg) + 1e-9
    _put_handle_at_gripper(world, np.eye(4))
    assert world.close_gripper(GRIPPER, "left")
    T_box_handle = _task(box_flip).box.handle("left").pose.matrix()

    def held_handle() -> np.ndarray:  # the handle in the grasp frame
        return np.linalg.inv(world.T_world_grasp(GRIPPER)) @ world.T_world_box() @ T_box_handle

    assert grasp_error(held_handle(), T_slip) == pytest.approx((0.0, 0.0), abs=1e-5)
    T_start = world.T_world_grasp(GRIPPER)
    command = np.zeros(len(world.robot.joint_names))
    command[world.robot.joint_names.index("arm_left_1_joint")] = -0.5  # arm forward
    command[world.robot.joint_names.index("arm_left_4_joint")] = -0.8  # elbow bends
    world.command(command)
    world.step(400)
    world.command(np.zeros_like(command))
    world.step(100)
    assert grasp_error(world.T_world_grasp(GRIPPER), T_start)[0] > 0.1  # the gripper moved
    drift_m, drift_rad = grasp_error(held_handle(), T_slip)
    assert drift_m < 0.001 and drift_rad < math.radians(0.5)
    assert world.root_tilt_rad() < math.radians(2.0)
    world.open_gripper()
    assert world.held is None
    z_held = world.T_world_box()[2, 3]
    world.step(200)
    assert z_held - world.T_world_box()[2, 3] > 0.03  # released: it drops (onto the table)
    world.close()


@pytest.mark.parametrize("drift_max_m", [0.01, 0.0025])
def test_held_box_drifts_slowly_along_the_sampled_direction_up_to_its_bound(
    box_flip: Scenario, talos: RobotModel, drift_max_m: float
) -> None:
    slip = dataclasses.replace(box_flip.faults.object_slip, drift_max_m=drift_max_m)
    scenario = dataclasses.replace(
        box_flip, faults=dataclasses.replace(box_flip.faults, object_slip=slip)
    )
    world = _world(scenario, talos, seed=5)
    assert slip.drift_m_s > 0.0
    _put_handle_at_gripper(world, np.eye(4))
    assert world.close_gripper(GRIPPER, "left")
    T_box_handle = _task(box_flip).box.handle("left").pose.matrix()

    def held_handle() -> np.ndarray:  # the handle in the grasp frame
        return np.linalg.inv(world.T_world_grasp(GRIPPER)) @ world.T_world_box() @ T_box_handle

    T_before = held_handle()
    ticks = 400  # 2 s at 200 Hz: 4 mm at 2 mm/s, unless the bound stops it first
    for _ in range(ticks):
        world.step_tick()
    held_s = ticks * box_flip.timing.steps_per_tick * box_flip.timing.physics_dt_s
    T_after = held_handle()
    # The slide is along the sampled direction of the handle frame, at the configured speed.
    moved_in_handle = T_before[:3, :3].T @ (T_after[:3, 3] - T_before[:3, 3])
    slid_m = min(slip.drift_m_s * held_s, drift_max_m)
    expected = np.array(world.box_faults.drift_direction) * slid_m
    assert np.linalg.norm(moved_in_handle - expected) < 0.0005
    assert world.slid_m == pytest.approx(slid_m)
    assert grasp_error(T_after, T_before)[1] < math.radians(0.2)  # a slide, not a turn
    world.open_gripper()
    T_released = world.T_world_box()
    for _ in range(100):
        world.step_tick()
    assert world.held is None
    assert np.linalg.norm(world.T_world_box()[:3, 3] - T_released[:3, 3]) > 0.03  # it drops
    world.close()


def test_a_slip_into_the_table_leaves_the_box_on_its_top(box_flip: Scenario) -> None:
    task = _task(box_flip)
    surface = task.surface
    T_world_surface = surface.pose.matrix()
    top_z = T_world_surface[2, 3] + surface.size_m[2] / 2.0
    size = task.box.size_m
    resting = task.box.pose.matrix()
    sunk = resting @ _turn(0, math.radians(6.0))
    sunk[2, 3] -= 0.008  # 8 mm down and turned: corners inside the table
    raised = raised_above_surface(sunk, size, T_world_surface, surface.size_m)
    half = np.array(size) / 2.0
    signs = np.array(list(np.ndindex(2, 2, 2))) * 2 - 1
    lowest = min((raised[:3, :3] @ (signs * half).T)[2] + raised[2, 3])
    assert top_z <= lowest <= top_z + 0.001  # on the top, not above it
    assert np.allclose(raised[:3, :3], sunk[:3, :3]) and np.allclose(raised[:2, 3], sunk[:2, 3])
    lifted = resting.copy()
    lifted[2, 3] += 0.05
    assert np.array_equal(
        raised_above_surface(lifted, size, T_world_surface, surface.size_m), lifted
    )
