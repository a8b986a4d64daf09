"""The world builds, follows joint and base velocity commands, and is deterministic."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

from components.scenario import Scenario
from sim.base import PlanarPose, integrate_unicycle
from sim.world import World

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def world(nominal: Scenario) -> Iterator[World]:
    w = World(nominal, seed=0, render=False)
    yield w
    w.close()


def test_default_scenario_builds_at_start_pose(world: World, nominal: Scenario) -> None:
    np.testing.assert_allclose(world.robot.joint_positions(), nominal.robot.home, atol=1e-6)
    start = world.true_base_pose()
    assert (start.x_m, start.y_m, start.yaw_rad) == nominal.robot.base_start.as_tuple()
    # The tool link sits at the nominal pose in the holder (no fault).
    T_holder = world.robot.link_pose(nominal.tool.holder_frame)
    np.testing.assert_allclose(
        np.linalg.inv(T_holder) @ world.T_world_tool(),
        nominal.tool.pose_in_holder.matrix(),
        atol=1e-5,
    )


def test_joint_velocity_command_moves_joints(world: World, nominal: Scenario) -> None:
    world.reset_robot(nominal.robot.home, PlanarPose(0.0, 0.0, 0.0))
    velocity = np.zeros(10)
    velocity[[0, 1, 3, 8]] = [0.02, 0.3, -0.2, 0.4]  # torso, arm_1, arm_3, head_1
    world.command(velocity, 0.0, 0.0)
    q0 = world.robot.joint_positions()
    for _ in range(100):  # 0.5 s
        world.step_tick()
    moved = world.robot.joint_positions() - q0
    np.testing.assert_allclose(moved, velocity * 0.5, atol=2e-3)
    np.testing.assert_allclose(world.joint_velocities(), velocity, atol=2e-2)


def test_base_command_follows_unicycle(world: World, nominal: Scenario) -> None:
    world.reset_robot(nominal.robot.home, PlanarPose(0.0, 0.0, 0.0))
    world.command(np.zeros(10), 0.5, 0.4)
    for _ in range(200):  # 1 s
        world.step_tick()
    expected = integrate_unicycle(PlanarPose(0.0, 0.0, 0.0), 0.5, 0.4, 1.0)
    pose = world.true_base_pose()
    assert pose.x_m == pytest.approx(expected.x_m, abs=1e-9)
    assert pose.y_m == pytest.approx(expected.y_m, abs=1e-9)
    assert pose.yaw_rad == pytest.approx(0.4, abs=1e-9)
    T_base_link = world.robot.link_pose("base_footprint")
    assert T_base_link[0, 3] == pytest.approx(expected.x_m, abs=1e-5)
    assert math.atan2(T_base_link[1, 0], T_base_link[0, 0]) == pytest.approx(0.4, abs=1e-5)


def _run(scenario: Scenario, seed: int) -> bytes:
    w = World(scenario, seed=seed, render=False)
    out = []
    for k in range(300):
        v = np.zeros(10)
        v[1:8] = 0.3 * np.sin(0.01 * k + np.arange(7))
        w.command(v, 0.2, 0.1)
        w.step_tick()
        out.append(w.encoder_positions().tobytes() + w.joint_velocities().tobytes())
    w.close()
    return b"".join(out)


def test_same_seed_and_commands_give_identical_joint_states(scenario: Scenario) -> None:
    assert _run(scenario, 7) == _run(scenario, 7)
