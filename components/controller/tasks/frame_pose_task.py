"""SE(3) pose of a robot frame in the world (end effector, humanoid sole)."""

from __future__ import annotations

from components.controller.errors import InvalidControllerConfig
from components.controller.tasks.relative_pose_task import RelativePoseTask
from components.controller.tasks.task import FloatArray, Reference, TaskTerms
from components.robot_model import RobotModel


class FramePoseTask(RelativePoseTask):
    """Pose T_world_frame of a robot frame, error log(T⁻¹ T*) in the frame (m, rad).

    For a humanoid, the feet tasks are frame pose tasks on the sole frames: their reference is
    the planned sole placement, which stays fixed while the foot is in contact. A sole's
    position and orientation errors may take different gains (`angular_gain`): see
    `synthesis.HumanoidFrames`.
    """

    def __init__(
        self,
        robot: RobotModel,
        name: str,
        frame: str,
        *,
        gain: float = 1.0,
        angular_gain: float | None = None,
    ) -> None:
        """Build the task.

        Args:
            robot: Robot model.
            name: Task name.
            frame: Robot frame whose world pose is controlled.
            gain: λ, in 1/s (of every row, or of the linear rows when `angular_gain` is set).
            angular_gain: λ of the angular rows, in 1/s; None: `gain`.
        """
        super().__init__(robot, name, frame, gain=gain)
        if angular_gain is not None and not (angular_gain >= 0.0 and angular_gain < float("inf")):
            raise InvalidControllerConfig(
                f"task {name!r}: angular gain must be finite and >= 0: {angular_gain}"
            )
        self.angular_gain = self.gain if angular_gain is None else float(angular_gain)

    def compute_terms(self, robot: RobotModel, q: FloatArray, reference: Reference) -> TaskTerms:
        """As `RelativePoseTask`, with the angular rows' desired rate at `angular_gain`."""
        terms = super().compute_terms(robot, q, reference)
        if self.angular_gain == self.gain:
            return terms
        rate = terms.desired_rate.copy()
        rate[3:] -= (self.angular_gain - self.gain) * terms.error[3:]
        return TaskTerms(terms.error, terms.jacobian, rate)
