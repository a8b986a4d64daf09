"""Render the head camera and an overview camera of a scenario, for a person to look at.

Tiago's deburring world (`sim/world.py`) or Talos's box-flip world (`sim/box_flip_world.py`),
by the scenario's task.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt
import sapien

from components.scenario import Scenario
from components.scenario.task import BoxFlipTask
from sim.base import PlanarPose
from sim.box_flip_world import BoxFlipWorld
from sim.camera import add_free_camera, capture_rgb
from sim.world import World


def overview_eye(scenario: Scenario) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """An eye point and target showing both the robot's start and the part (world, m)."""
    start = np.array([scenario.robot.base_start.x_m, scenario.robot.base_start.y_m, 0.8])
    part = scenario.part.pose.matrix()[:3, 3]
    target = (start + part) / 2
    span = np.linalg.norm(part[:2] - start[:2])
    return target + np.array([-0.3 * span, -1.3 * span, 1.0 + 0.4 * span]), target


def render_snapshot(
    scenario: Scenario, seed: int, posture: str = "home", base: PlanarPose | None = None
) -> npt.NDArray[np.uint8]:
    """Head-camera image (left) and overview image (right), side by side, RGB.

    Args:
        scenario: The scenario.
        seed: The world's seed (faults as sampled for it; the head image has its image
            faults); the CLI passes `component_seed(run seed, "sim")`, as a run does.
        posture: Named posture of the robot.
        base: Base pose (default: the scenario's start pose).
    """
    if isinstance(scenario.task, BoxFlipTask):
        return _render_box_flip(scenario, seed, posture, base)
    world = World(scenario, seed)
    try:
        world.reset_robot(scenario.robot.posture(posture), base or world.true_base_pose())
        world.step()
        eye, target = overview_eye(scenario)
        overview = add_free_camera(world.scene, eye, target, 640, 480, 55.0)
        return _side_by_side(world, overview)
    finally:
        world.close()


def _side_by_side(
    world: World | BoxFlipWorld, overview: sapien.render.RenderCameraComponent
) -> npt.NDArray[np.uint8]:
    """The head image (with its faults; fault-free if the frame is dropped) beside the
    overview, both 640x480."""
    head = world.capture()
    if head is None:
        head = world.render_true()
    head = np.asarray(cv2.resize(head, (640, 480)), dtype=np.uint8)  # stays uint8
    return np.concatenate([head, capture_rgb(world.scene, overview)], axis=1)


def _render_box_flip(
    scenario: Scenario, seed: int, posture: str, base: PlanarPose | None
) -> npt.NDArray[np.uint8]:
    world = BoxFlipWorld(scenario, seed)
    try:
        start = PlanarPose(*scenario.robot.base_start.as_tuple())
        world.reset_robot(scenario.robot.posture(posture), base or start)
        world.step()
        # From the robot's right front, the whole robot and the table in view.
        target = (world.T_world_root()[:3, 3] + world.T_world_surface()[:3, 3]) / 2
        target[2] = 0.8
        overview = add_free_camera(
            world.scene, target + np.array([0.9, -2.4, 0.9]), target, 640, 480, 55.0
        )
        return _side_by_side(world, overview)
    finally:
        world.close()


def write_snapshot(image: npt.NDArray[np.uint8], out: Path) -> None:
    """Write an RGB image as PNG."""
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
