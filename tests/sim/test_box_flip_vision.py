"""Vision on the box flip: box and table poses from their tags in rendered head images."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt
import pinocchio as pin
import pytest

from components.planner.box_flip import search_box_flip
from components.planner.box_flip_problem import build_box_flip_problem
from components.planner.result import PlannedPath
from components.robot_model import build_robot_model
from components.robot_model.talos_grasp import talos_grasp_frames
from components.scenario import Faults, load_scenario
from components.scenario.task import BoxFlipTask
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


def test_the_gripper_on_the_handle_is_measured_by_its_tags_and_the_boxs() -> None:
    # What an approach part servoes: the grasp frame in the handle, both read off one image
    # (the gripper by the tags on its base link), at the planned grasp and halfway there.
    scenario = dataclasses.replace(load_scenario(BOX_FLIP), faults=Faults())
    problem = build_box_flip_problem(scenario)
    plan = search_box_flip(problem, 0).result
    assert isinstance(plan, PlannedPath), plan
    approach = next(p for p in plan.parts if p.kind == "approach")
    link, handle = f"gripper_{approach.gripper}_base_link", approach.handle.split("/")[-1]
    (grasp,) = [g for g in talos_grasp_frames() if g.parent_frame == link]
    task = scenario.task
    assert isinstance(task, BoxFlipTask)
    T_box_handle = next(h.pose.matrix() for h in task.box.handles if h.name == handle)
    world = BoxFlipWorld(scenario, 0, render=True, robot_model=problem.robot)
    tag_map = build_tag_map(str(BOX_FLIP))
    try:
        camera = CameraModel.from_intrinsics(*world.reported_intrinsics())
        for t in (0.5 * (approach.t_start_s + approach.t_end_s), approach.t_end_s):
            q = plan.trajectory.evaluate(problem.model, t).q
            world.robot.reset(q[7:], pin.XYZQUATToSE3(q[:7]).homogeneous)
            gray = np.asarray(cv2.cvtColor(world.render_true(), cv2.COLOR_RGB2GRAY), np.uint8)
            estimates = estimate_object_poses(TagDetector().detect(gray).observations, tag_map,
                                              camera)  # fmt: skip
            seen = {e.object_name: e.T_cam_object for e in estimates}
            assert {link, "box"} <= set(seen), (t, sorted(seen))
            measured = (np.linalg.inv(T_box_handle) @ np.linalg.inv(seen["box"]) @ seen[link]
                        @ grasp.matrix())  # fmt: skip
            T_world_grasp = world.T_world_grasp(link)
            assert T_world_grasp is not None
            true = np.linalg.inv(world.T_world_box() @ T_box_handle) @ T_world_grasp
            dp, dr = _errors(measured, true)
            print(f"t = {t:.2f} s: {dp * 1e3:.2f} mm, {np.degrees(dr):.2f} deg")
            assert dp < 3e-3 and dr < np.radians(1.0), (t, dp, np.degrees(dr))
    finally:
        world.close()
