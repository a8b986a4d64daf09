"""Control tasks: one class per module, all implementing `Task`."""

from components.controller.tasks.base_trajectory_task import BaseTrajectoryTask
from components.controller.tasks.com_task import ComTask
from components.controller.tasks.frame_pose_task import FramePoseTask
from components.controller.tasks.model_pass import ModelPass, ReferencePass
from components.controller.tasks.posture_task import PostureTask
from components.controller.tasks.relative_pose_task import RelativePoseTask
from components.controller.tasks.task import Reference, Task, TaskTerms

__all__ = [
    "BaseTrajectoryTask",
    "ComTask",
    "FramePoseTask",
    "ModelPass",
    "PostureTask",
    "Reference",
    "ReferencePass",
    "RelativePoseTask",
    "Task",
    "TaskTerms",
]
