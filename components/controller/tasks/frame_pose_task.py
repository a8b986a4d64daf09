"""SE(3) pose of a robot frame in the world (end effector, humanoid sole)."""

from __future__ import annotations

from components.controller.tasks.relative_pose_task import RelativePoseTask
from components.robot_model import RobotModel


class FramePoseTask(RelativePoseTask):
    """Pose T_world_frame of a robot frame, error log(T⁻¹ T*) in the frame (m, rad).

    For a humanoid, the feet tasks are frame pose tasks on the sole frames: their reference is
    the planned sole placement, which stays fixed while the foot is in contact.
    """

    def __init__(self, robot: RobotModel, name: str, frame: str, *, gain: float = 1.0) -> None:
        """Build the task.

        Args:
            robot: Robot model.
            name: Task name.
            frame: Robot frame whose world pose is controlled.
            gain: λ, in 1/s.
        """
        super().__init__(robot, name, frame, gain=gain)
