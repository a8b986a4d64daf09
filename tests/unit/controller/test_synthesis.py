"""The synthesis table: edge kind → prioritised task list (paper §III-B)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from components.controller import (
    EDGE_KIND_ROLES,
    GRIPPER_IN_HANDLE,
    OBJECT_IN_SURFACE,
    BaseTrajectoryTask,
    ComTask,
    ControllerError,
    FramePoseTask,
    PartFrames,
    PostureTask,
    RelativePoseTask,
    UnknownEdgeKind,
    build_controller,
)
from components.controller.tasks.task import Reference

HOLE = tuple(tuple(r) for r in np.eye(4))
FRAMES = PartFrames(
    gripper_frame="drill_tip",
    T_world_handle=HOLE,
    object_frame="arm_tool_link",
    T_world_surface=HOLE,
)


def _kinds(levels) -> list[list[type]]:
    return [[type(t) for t in level] for level in levels]


def test_every_kind_has_the_system_task_first_and_the_posture_last() -> None:
    for roles in EDGE_KIND_ROLES.values():
        assert roles[0] == "system" and roles[-1] == "posture" and len(roles) <= 3


def test_approach_insert_and_retreat_servo_the_gripper_on_the_handle(tiago_robot) -> None:
    for kind in ("approach", "insert", "retreat"):
        levels = build_controller(tiago_robot, kind, FRAMES)
        assert _kinds(levels) == [[BaseTrajectoryTask], [RelativePoseTask], [PostureTask]]
        task = levels[1][0]
        assert isinstance(task, RelativePoseTask)
        assert task.measured and task.name == GRIPPER_IN_HANDLE and task.frame == "drill_tip"


def test_place_and_lift_servo_the_object_on_the_surface(tiago_robot) -> None:
    for kind in ("place", "lift"):
        levels = build_controller(tiago_robot, kind, FRAMES)
        task = levels[1][0]
        assert isinstance(task, RelativePoseTask)
        assert task.measured and task.name == OBJECT_IN_SURFACE and task.frame == "arm_tool_link"


def test_general_edges_have_no_edge_specific_task(tiago_robot) -> None:
    for kind in ("transit", "transfer"):
        assert _kinds(build_controller(tiago_robot, kind)) == [[BaseTrajectoryTask], [PostureTask]]


def test_open_loop_omits_the_measured_task(tiago_robot) -> None:
    levels = build_controller(tiago_robot, "approach", FRAMES, open_loop=True)
    assert _kinds(levels) == [[BaseTrajectoryTask], [PostureTask]]
    assert not any(t.measured for level in levels for t in level)


def test_humanoid_system_task_is_feet_and_centre_of_mass(talos_robot) -> None:
    frames = PartFrames(gripper_frame="gripper_left_base_link", T_world_handle=HOLE)
    levels = build_controller(talos_robot, "approach", frames)
    assert _kinds(levels) == [
        [FramePoseTask, FramePoseTask, ComTask],
        [RelativePoseTask],
        [PostureTask],
    ]
    feet = [t for t in levels[0][:2] if isinstance(t, FramePoseTask)]
    assert [t.frame for t in feet] == ["left_sole_link", "right_sole_link"]


def test_unknown_kind_and_missing_frames_fail_clearly(tiago_robot) -> None:
    with pytest.raises(UnknownEdgeKind, match="'fly'"):
        build_controller(tiago_robot, "fly")
    with pytest.raises(ControllerError, match="gripper/handle"):
        build_controller(tiago_robot, "approach")
    with pytest.raises(ControllerError, match="no_such_frame"):
        build_controller(tiago_robot, "approach", PartFrames("no_such_frame", HOLE))


def _edge_rate(robot, kind: str, frames: PartFrames, offset: np.ndarray) -> np.ndarray:
    """The edge task's desired rate at rest with its measurement `offset` (6,) off the plan."""
    (task,) = build_controller(robot, kind, frames)[1]
    assert isinstance(task, RelativePoseTask)
    q = pin.neutral(robot.model)
    measured = task.compute_model_pose(robot, q) * pin.exp6(offset)
    reference = Reference(q, np.zeros(robot.model.nv), {task.name: measured})
    return task.compute_terms(robot, q, reference).desired_rate


def test_a_humanoids_servo_corrects_a_large_error_slowly(talos_robot, tiago_robot) -> None:
    """A 10° slip seen at once must not swing a standing robot's arm (the regrasp scenario's
    seed 3 tipped backwards): Talos' edge correction is capped; Tiago's is not."""
    offset = np.array([0.03, 0.0, 0.0, 0.0, 0.17, 0.0])  # 3 cm and 10°
    frames = PartFrames(object_frame="gripper_left_base_link", T_world_surface=HOLE)
    rate = _edge_rate(talos_robot, "lift", frames, offset)
    linear, angular = np.linalg.norm(rate[:3]), np.linalg.norm(rate[3:])
    assert angular == pytest.approx(0.05, rel=1e-6) and linear < 0.02
    assert np.linalg.norm(np.cross(rate[:3], offset[:3])) < 1e-9  # the same direction, slower
    tiago = _edge_rate(tiago_robot, "lift", FRAMES, offset)
    assert np.linalg.norm(tiago[3:]) > 0.3  # λ = 2/s on 0.17 rad, unlimited
