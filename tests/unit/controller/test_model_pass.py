"""The kinematics pass shared by a controller's pose tasks is a cache: it never changes a bit."""

from __future__ import annotations

import numpy as np

from components.controller.tasks import FramePoseTask, ModelPass, Reference, RelativePoseTask
from components.robot_model import RobotModel

from .helpers import random_configuration, random_velocity, talos, tiago


def _tasks(robot: RobotModel, model_pass: ModelPass | None) -> list[RelativePoseTask]:
    left, right = "left_sole_link", "right_sole_link"
    return [
        FramePoseTask(robot, "left", left, row_gains=(0, 0, 0, 2, 2, 2), model_pass=model_pass),
        FramePoseTask(robot, "right", right, model_pass=model_pass),
        RelativePoseTask(
            robot, "hand", "gripper_left_base_link", relative_to=right, model_pass=model_pass
        ),
    ]


def test_pose_tasks_sharing_one_pass_give_the_bits_of_their_own_passes() -> None:
    robot, rng = talos(), np.random.default_rng(3)
    shared, alone = _tasks(robot, ModelPass(robot.model)), _tasks(robot, None)
    for _ in range(30):
        q = random_configuration(robot, rng)
        reference = Reference(random_configuration(robot, rng), random_velocity(robot, rng))
        # an interleaved model pose at another q, as a measurement's image time does
        q_image = random_configuration(robot, rng)
        for a, b in zip(shared, alone, strict=True):
            pose_a, pose_b = (
                a.compute_model_pose(robot, q_image),
                b.compute_model_pose(robot, q_image),
            )
            assert np.array_equal(pose_a.homogeneous, pose_b.homogeneous)
            terms_a, terms_b = (
                a.compute_terms(robot, q, reference),
                b.compute_terms(robot, q, reference),
            )
            for x, y in zip(terms_a, terms_b, strict=True):
                assert np.array_equal(x, y)
            assert np.array_equal(
                a.compute_model_pose(robot, q).homogeneous,
                b.compute_model_pose(robot, q).homogeneous,
            )


def test_a_pass_at_a_new_array_with_the_same_values_is_a_hit_and_a_changed_value_is_not() -> None:
    robot, rng = tiago(), np.random.default_rng(4)
    model_pass = ModelPass(robot.model)
    q = random_configuration(robot, rng)
    task = RelativePoseTask(robot, "tip", "arm_tool_link", model_pass=model_pass)
    before = task.compute_model_pose(robot, q).homogeneous
    moved = q.copy()
    moved[5] += 0.3
    assert not np.array_equal(task.compute_model_pose(robot, moved).homogeneous, before)
    assert np.array_equal(task.compute_model_pose(robot, q.copy()).homogeneous, before)
