"""The kinematics passes shared by a controller's tasks are caches: they never change a bit."""

from __future__ import annotations

import numpy as np

from components.controller.tasks import (
    ComTask,
    FramePoseTask,
    ModelPass,
    Reference,
    ReferencePass,
    RelativePoseTask,
    Task,
)
from components.robot_model import RobotModel

from .helpers import random_configuration, random_velocity, talos, tiago


def _tasks(robot: RobotModel, shared: bool) -> list[Task]:
    """Talos' pose and CoM tasks, sharing both passes or each with passes of its own."""
    left, right = "left_sole_link", "right_sole_link"
    passes = (
        {"model_pass": ModelPass(robot.model), "reference_pass": ReferencePass(robot.model)}
        if shared
        else {}
    )
    return [
        FramePoseTask(robot, "left", left, row_gains=(0, 0, 0, 2, 2, 2), **passes),
        FramePoseTask(robot, "right", right, **passes),
        # the CoM's Jacobian rewrites the joint Jacobians of the pass the hand reads after it
        ComTask(robot, axes=(0, 1), **passes),
        RelativePoseTask(robot, "hand", "gripper_left_base_link", relative_to=right, **passes),
        RelativePoseTask(robot, "tool", "gripper_right_base_link", **passes),
    ]


def test_tasks_sharing_the_passes_give_the_bits_of_their_own_passes() -> None:
    robot, rng = talos(), np.random.default_rng(3)
    shared, alone = _tasks(robot, shared=True), _tasks(robot, shared=False)
    for _ in range(30):
        q = random_configuration(robot, rng)
        reference = Reference(random_configuration(robot, rng), random_velocity(robot, rng))
        # an interleaved model pose at another q, as a measurement's image time does
        q_image = random_configuration(robot, rng)
        for a, b in zip(shared, alone, strict=True):
            if isinstance(a, RelativePoseTask) and isinstance(b, RelativePoseTask):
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
        for a, b in zip(shared, alone, strict=True):  # the pass after every task's terms
            if isinstance(a, RelativePoseTask) and isinstance(b, RelativePoseTask):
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


def test_the_reference_pass_is_computed_again_when_only_the_velocity_changes() -> None:
    robot, rng = talos(), np.random.default_rng(5)
    passes = {"model_pass": ModelPass(robot.model), "reference_pass": ReferencePass(robot.model)}
    com = ComTask(robot, axes=(0, 1), **passes)
    hand = RelativePoseTask(robot, "hand", "gripper_left_base_link", **passes)
    q, q_ref = random_configuration(robot, rng), random_configuration(robot, rng)
    v1, v2 = random_velocity(robot, rng), random_velocity(robot, rng)
    for task in (com, hand):
        first = task.compute_terms(robot, q, Reference(q_ref, v1)).desired_rate
        second = task.compute_terms(robot, q, Reference(q_ref.copy(), v2)).desired_rate
        again = task.compute_terms(robot, q, Reference(q_ref, v1.copy())).desired_rate
        assert not np.array_equal(first, second) and np.array_equal(first, again)
