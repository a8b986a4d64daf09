"""Vision on the box flip: box and table poses from their tags in rendered head images."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt
import pytest

from components.robot_model import build_robot_model
from components.scenario import Faults, load_scenario
from components.vision import CameraModel, TagDetector, estimate_object_poses
from components.vision.component import build_tag_map
from sim.box_flip_world import BoxFlipWorld

pytestmark = pytest.mark.sim
BOX_FLIP = Path(__file__).resolve().parents[2] / "scenarios" / "box_flip.toml"


def _errors(T: npt.NDArray[np.float64], T_true: npt.NDArray[np.float64]) -> tuple[float, float]:
    cos = (np.trace(T_true[:3, :3].T @ T[:3, :3]) - 1) / 2
    return float(np.linalg.norm(T[:3, 3] - T_true[:3, 3])), float(np.arccos(np.clip(cos, -1, 1)))


def test_box_and_table_poses_match_ground_truth_at_the_start_pose() -> None:
    # The seeded table offset is kept (the box stands on the moved table): vision must see
    # where they really are, which the planner does not know.
    scenario = load_scenario(BOX_FLIP)
    scenario = dataclasses.replace(
        scenario, faults=dataclasses.replace(Faults(), surface_pose=scenario.faults.surface_pose)
    )
    world = BoxFlipWorld(
        scenario, 3, render=True, robot_model=build_robot_model(scenario.robot_spec())
    )
    try:
        world.step(20)  # settle on the floor
        gray = np.asarray(cv2.cvtColor(world.render_true(), cv2.COLOR_RGB2GRAY), dtype=np.uint8)
        observations = TagDetector().detect(gray).observations
        camera = CameraModel.from_intrinsics(*world.reported_intrinsics())
        estimates = estimate_object_poses(observations, build_tag_map(str(BOX_FLIP)), camera)
        measured = {e.object_name: e.T_cam_object for e in estimates}
        T_camera_world = np.linalg.inv(world.T_world_camera())
        truth = {"box": T_camera_world @ world.T_world_box(),
                 "table": T_camera_world @ world.T_world_surface()}  # fmt: skip
    finally:
        world.close()
    assert set(measured) == {"box", "table"}
    for name, T_true in truth.items():
        dp, dr = _errors(measured[name], T_true)
        print(f"{name}: {dp * 1e3:.2f} mm, {np.degrees(dr):.2f} deg")
        assert dp < 3e-3 and dr < np.radians(1.0), (name, dp, np.degrees(dr))
    # What the place parts servo: the box in the table frame.
    T_table_box = np.linalg.inv(measured["table"]) @ measured["box"]
    dp, dr = _errors(T_table_box, np.linalg.inv(truth["table"]) @ truth["box"])
    print(f"box in table: {dp * 1e3:.2f} mm, {np.degrees(dr):.2f} deg")
    assert dp < 3e-3 and dr < np.radians(1.0), (dp, np.degrees(dr))
