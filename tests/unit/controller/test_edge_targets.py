"""Box flip: the approach measures the gripper by its own tags when the scenario puts tags on
it, through the kinematics from the camera when it does not."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin

from bus_schemas import PlanPart
from components.controller.edge_targets import BoxFlipTargets
from components.controller.measurement import SeenObjects
from components.controller.synthesis import GRIPPER_IN_HANDLE, OBJECT_IN_SURFACE
from components.robot_model.talos_grasp import talos_grasp_frames
from components.scenario import Scenario, load_scenario

BOX_FLIP = Path(__file__).resolve().parents[3] / "scenarios" / "box_flip.toml"
APPROACH = PlanPart(0.0, 1.0, "approach", "approach", "left", "box/left", "box", "table")


def _seen(poses: dict[str, np.ndarray]) -> SeenObjects:
    return SeenObjects(0, tuple((n, tuple(T.ravel().tolist())) for n, T in poses.items()))


def _untagged(scenario: Scenario) -> Scenario:
    return dataclasses.replace(scenario, robot=dataclasses.replace(scenario.robot, tagged_links=()))


def test_a_tagged_gripper_is_measured_by_its_tags_in_the_same_image() -> None:
    scenario = load_scenario(BOX_FLIP)
    targets = BoxFlipTargets(scenario)
    target = targets.target(GRIPPER_IN_HANDLE, APPROACH, None)
    link = "gripper_left_base_link"
    assert target.robot_frame is None  # no kinematic chain from the camera
    assert targets.image_sets[target.image_set] == (link, "box")
    assert "gripper_left_base_link and box" in targets.seen_phrases[target.image_set]
    # T_handle_grasp from the two seen poses, whatever the camera's pose
    T_cam_box = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.array([0.1, -0.05, 0.6]))
    T_cam_link = pin.SE3(pin.rpy.rpyToMatrix(-0.4, 0.2, 1.0), np.array([-0.2, 0.0, 0.45]))
    seen = _seen({link: T_cam_link.homogeneous, "box": T_cam_box.homogeneous})
    (grasp,) = [g for g in talos_grasp_frames() if g.parent_frame == link]
    T_box_handle = targets.T_box_handle("left")
    expected = (
        np.linalg.inv(T_box_handle)
        @ np.linalg.inv(T_cam_box.homogeneous)
        @ T_cam_link.homogeneous
        @ grasp.matrix()
    )
    np.testing.assert_allclose(target.measurement.compute(seen), expected, atol=1e-12)


def test_an_untagged_gripper_is_measured_through_the_kinematics() -> None:
    targets = BoxFlipTargets(_untagged(load_scenario(BOX_FLIP)))
    target = targets.target(GRIPPER_IN_HANDLE, APPROACH, None)
    assert target.robot_frame == "gripper_left_grasp"
    assert targets.image_sets[target.image_set] == ("box",)
    assert len(targets.image_sets) == 2  # the box alone, the box with the table


def test_the_place_still_measures_the_box_on_the_table() -> None:
    targets = BoxFlipTargets(load_scenario(BOX_FLIP))
    place = PlanPart(1.0, 2.0, "place", "place", "left", "box/left", "box", "table")
    target = targets.target(OBJECT_IN_SURFACE, place, None)
    assert targets.image_sets[target.image_set] == ("box", "table")
    assert target.robot_frame is None
