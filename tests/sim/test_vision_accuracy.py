"""Vision against ground truth on rendered SAPIEN images of the default scene (0.6–1.2 m)."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator

import cv2
import numpy as np
import numpy.typing as npt
import pytest

from components.scenario import Faults, Scenario, load_scenario
from components.vision import CameraModel, TagDetector, estimate_object_poses
from components.vision.component import build_tag_map
from sim.base import PlanarPose
from sim.world import World
from tests.sim.conftest import SCENARIO

pytestmark = pytest.mark.sim

# Base poses in front of the plate: the camera sees the part from ~0.8, ~1.0 and ~1.2 m.
BASES = (PlanarPose(1.221, 0.233, 0.0), PlanarPose(1.0, 0.233, 0.0), PlanarPose(0.8, 0.233, 0.0))


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    scenario = dataclasses.replace(load_scenario(SCENARIO), faults=Faults())
    w = World(scenario, 0, render=True)
    yield w
    w.close()


def _gray(rgb: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]:
    # OpenCV is typed as returning any Mat; grey of a uint8 image is uint8
    return np.asarray(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY), dtype=np.uint8)


def _estimate(world: World, rgb: npt.NDArray[np.uint8]) -> dict[str, npt.NDArray[np.float64]]:
    observations = TagDetector().detect(_gray(rgb)).observations
    camera = CameraModel.from_intrinsics(*world.reported_intrinsics())
    estimates = estimate_object_poses(observations, build_tag_map(str(SCENARIO)), camera)
    return {e.object_name: e.T_cam_object for e in estimates}


def _truth(world: World, name: str) -> npt.NDArray[np.float64]:
    return np.linalg.inv(world.T_world_camera()) @ world.T_world_object(name)


def _errors(T: npt.NDArray[np.float64], T_true: npt.NDArray[np.float64]) -> tuple[float, float]:
    cos = (np.trace(T_true[:3, :3].T @ T[:3, :3]) - 1) / 2
    return float(np.linalg.norm(T[:3, 3] - T_true[:3, 3])), float(np.arccos(np.clip(cos, -1, 1)))


def _view(world: World, base: PlanarPose) -> npt.NDArray[np.uint8]:
    world.reset_robot(world.scenario.robot.posture("pre_drill"), base)
    return world.render_true()


@pytest.mark.parametrize("base", BASES, ids=lambda b: f"x{b.x_m}")
def test_part_and_drill_poses_match_ground_truth(world: World, base: PlanarPose) -> None:
    est = _estimate(world, _view(world, base))
    distance = float(np.linalg.norm(_truth(world, "part")[:3, 3]))
    assert 0.6 <= distance <= 1.3
    dp, dr = _errors(est["part"], _truth(world, "part"))
    assert dp < 1.5e-3 and dr < np.radians(0.6), (distance, dp, np.degrees(dr))
    dp, dr = _errors(est["drill"], _truth(world, "drill"))
    assert dp < 2.5e-3 and dr < np.radians(0.3), (dp, np.degrees(dr))


def _tip_in_hole(
    scenario: Scenario, T_cam_part: npt.NDArray, T_cam_drill: npt.NDArray
) -> npt.NDArray:
    T_part_hole = next(h for h in scenario.part.holes if h.name == "h4").T_part_hole()
    T_drill_tip = scenario.tool.bit.T_tool_tip()
    return np.linalg.inv(T_part_hole) @ np.linalg.inv(T_cam_part) @ T_cam_drill @ T_drill_tip


def test_tool_tip_to_hole_relative_pose_is_millimetric(world: World) -> None:
    est = _estimate(world, _view(world, BASES[0]))
    measured = _tip_in_hole(world.scenario, est["part"], est["drill"])
    true = _tip_in_hole(world.scenario, _truth(world, "part"), _truth(world, "drill"))
    lateral = float(np.hypot(*(measured[:2, 3] - true[:2, 3])))  # across the hole's axis
    axis_angle = float(np.arccos(np.clip(measured[:3, 2] @ true[:3, 2], -1, 1)))
    assert lateral < 1.0e-3, lateral  # the radial clearance is 2 mm
    assert axis_angle < np.radians(0.3), np.degrees(axis_angle)


def test_tag_corners_are_subpixel(world: World) -> None:
    rgb = _view(world, BASES[0])
    observations = TagDetector().detect(_gray(rgb)).observations
    assert {o.tag_id for o in observations} >= {0, 1, 2, 10, 11}
    for o in observations:
        true = world.project(world.tag_corners_world(o.tag_id))
        assert np.max(np.linalg.norm(o.corners_px - true, axis=1)) < 0.5, o.tag_id


@pytest.mark.parametrize("damage", ["noise", "blur", "occlusion"])
def test_robust_to_noise_blur_and_partial_occlusion(world: World, damage: str) -> None:
    rgb = _view(world, BASES[0]).copy()  # three part tags in view: two stay whole
    rng = np.random.default_rng(0)
    if damage == "noise":
        rgb = np.clip(rgb + rng.normal(0, 4.0, rgb.shape), 0, 255).astype(np.uint8)
    elif damage == "blur":
        rgb = np.asarray(cv2.GaussianBlur(rgb, (5, 5), 1.0), dtype=np.uint8)
    else:  # hide half of one part tag
        corners = world.project(world.tag_corners_world(2))
        (u0, v0), (u1, v1) = corners.min(axis=0).astype(int), corners.max(axis=0).astype(int)
        rgb[v0 : v1 + 1, u0 : (u0 + u1) // 2] = 40
    est = _estimate(world, rgb)
    dp, dr = _errors(est["part"], _truth(world, "part"))
    assert dp < 3e-3 and dr < np.radians(1.0), (damage, dp, np.degrees(dr))


def test_no_false_positive_when_no_tag_is_in_view(world: World) -> None:
    joints = np.array(world.scenario.robot.home)
    names = [name for name, _ in dict(world.scenario.robot.postures)["home"]]
    head = names.index("head_1_joint")
    joints[head] = 1.2  # look to the side, away from the plate
    world.reset_robot(joints, PlanarPose(0.0, 0.0, 0.0))
    rgb = world.render_true()
    observations = TagDetector().detect(_gray(rgb)).observations
    assert observations == ()
    assert _estimate(world, rgb) == {}
