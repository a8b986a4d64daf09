"""SE(3) pose of a robot frame in the world (end effector, humanoid sole)."""

from __future__ import annotations

import numpy as np

from components.controller.errors import InvalidControllerConfig
from components.controller.tasks.model_pass import ModelPass, ReferencePass
from components.controller.tasks.relative_pose_task import RelativePoseTask
from components.robot_model import RobotModel


class FramePoseTask(RelativePoseTask):
    """Pose T_world_frame of a robot frame, error log(T⁻¹ T*) in the frame (m, rad).

    For a humanoid, the feet tasks are frame pose tasks on the sole frames: their reference is
    the planned sole placement, which stays fixed while the foot is in contact. Each row of
    the error (x, y, z, then rotations, in the frame) may take its own gain (`row_gains`):
    see `synthesis.HumanoidFrames`.
    """

    def __init__(
        self,
        robot: RobotModel,
        name: str,
        frame: str,
        *,
        gain: float = 1.0,
        row_gains: tuple[float, float, float, float, float, float] | None = None,
        model_pass: ModelPass | None = None,
        reference_pass: ReferencePass | None = None,
    ) -> None:
        """Build the task.

        Args:
            robot: Robot model.
            name: Task name.
            frame: Robot frame whose world pose is controlled.
            gain: λ, in 1/s, of every row (when `row_gains` is None).
            row_gains: λ of each row, in 1/s (x, y, z, rx, ry, rz in the frame).
            model_pass: The kinematics pass at q shared with the controller's other pose
                tasks; one of its own when None.
            reference_pass: The pass at (q_ref, v_ref) shared likewise.
        """
        super().__init__(
            robot,
            name,
            frame,
            gain=gain,
            model_pass=model_pass,
            reference_pass=reference_pass,
        )
        if row_gains is not None:
            gains = np.asarray(row_gains, dtype=np.float64)
            if gains.shape != (6,) or not np.all(np.isfinite(gains)) or np.any(gains < 0.0):
                raise InvalidControllerConfig(
                    f"task {name!r}: row_gains must be 6 finite gains >= 0, got {row_gains}"
                )
            self._rate_gain = gains
