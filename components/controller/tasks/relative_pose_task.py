"""Relative pose of a robot frame w.r.t. another robot frame or a fixed world frame.

The edge-specific task of the paper (§III-B): the tool (gripper) w.r.t. the part (handle) it
approaches, or the held object w.r.t. the surface it is put on. Kinematic: its current value
comes from the model. Measured: its current value is a measurement (vision), and only its
Jacobian comes from the model — so its error does not see the base localisation error.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.controller.errors import ShapeMismatch, UnknownTaskFrame
from components.controller.tasks.model_pass import ModelPass, ReferencePass
from components.controller.tasks.se3_error import (
    compute_se3_error,
    relative_body_jacobian,
    relative_body_velocity,
)
from components.controller.tasks.task import Reference, Task, TaskTerms
from components.robot_model import RobotModel

FloatArray = npt.NDArray[np.float64]

_LOCAL = pin.ReferenceFrame.LOCAL


def resolve_frame(robot: RobotModel, name: str) -> int:
    """Frame id of `name` in the robot model.

    Raises:
        UnknownTaskFrame: If the model has no such frame.
    """
    if not robot.model.existFrame(name):
        raise UnknownTaskFrame(name, (f.name for f in robot.model.frames))
    return int(robot.model.getFrameId(name))


def as_se3(T: npt.ArrayLike, what: str) -> pin.SE3:
    """A pinocchio SE3 from a 4x4 homogeneous matrix (or an SE3)."""
    if isinstance(T, pin.SE3):
        return T
    matrix = np.asarray(T, dtype=np.float64)
    if matrix.shape != (4, 4):
        raise ShapeMismatch(what, (4, 4), matrix.shape)
    return pin.SE3(matrix)


def _limited(correction: FloatArray, linear: float, angular: float) -> FloatArray:
    """`correction` (6,) scaled down so that its linear and angular norms are within bounds."""
    c = correction.tolist()  # math on six floats: a tenth of np.linalg.norm's cost
    scale = min(
        1.0,
        linear / max(math.hypot(c[0], c[1], c[2]), 1e-12),
        angular / max(math.hypot(c[3], c[4], c[5]), 1e-12),
    )
    return correction * scale if scale < 1.0 else correction


class RelativePoseTask(Task):
    """Pose T_target_frame of robot frame `frame` in a target frame; error log(T⁻¹ T*).

    The target is either a robot frame (`relative_to`) or a frame fixed in the world
    (`T_world_target`, e.g. a hole of a part that stands still). The error and its Jacobian
    are expressed in `frame` (body coordinates), linear rows first (m), then angular (rad).
    """

    def __init__(
        self,
        robot: RobotModel,
        name: str,
        frame: str,
        *,
        relative_to: str | None = None,
        T_world_target: npt.ArrayLike | None = None,
        measured: bool = False,
        gain: float = 1.0,
        model_pass: ModelPass | None = None,
        max_correction: tuple[float, float] | None = None,
        reference_pass: ReferencePass | None = None,
    ) -> None:
        """Build the task.

        Args:
            robot: Robot model.
            name: Task name (measurements are looked up under it).
            frame: Robot frame whose pose is controlled (e.g. ``drill_tip``).
            relative_to: Robot frame the pose is expressed in; None for a world-fixed target.
            T_world_target: Pose of the world-fixed target (4x4); identity when omitted.
            measured: Take the current value from `Reference.measurements[name]` (a 4x4
                matrix or a `pin.SE3`).
            gain: λ, in 1/s.
            model_pass: The kinematics pass at q shared with the other pose tasks of the
                controller; one of its own when None.
            max_correction: (m/s, rad/s): the feedback −λe is scaled down, as a whole, until
                its linear and angular norms are within these (None: not limited).
            reference_pass: The kinematics pass at (q_ref, v_ref) shared with the other
                tasks; one of its own when None.
        """
        super().__init__(name, gain)
        self.measured = measured
        self.frame = frame
        self.relative_to = relative_to
        self._frame_id = resolve_frame(robot, frame)
        self._target_id = None if relative_to is None else resolve_frame(robot, relative_to)
        # None for the world itself (a sole, an end effector): its pose needs no change of frame
        self._T_world_target = None if T_world_target is None else as_se3(T_world_target, name)
        self._fixed: tuple[bytes, pin.SE3] | None = None  # the last fixed reference converted
        self._model_pass = ModelPass(robot.model) if model_pass is None else model_pass
        self._reference_pass = (
            ReferencePass(robot.model) if reference_pass is None else reference_pass
        )
        # λ of the desired rate: the task's gain, or one per row (see `FramePoseTask`)
        self._rate_gain: float | FloatArray = self.gain
        self._max_correction = max_correction

    @property
    def dim(self) -> int:
        return 6

    @property
    def linear_rows(self) -> tuple[int, ...]:
        return (0, 1, 2)

    @property
    def angular_rows(self) -> tuple[int, ...]:
        return (3, 4, 5)

    def compute_model_pose(self, robot: RobotModel, q: FloatArray) -> pin.SE3:
        """T_target_frame(q) from the kinematic model."""
        data = self._model_pass.at(q)
        # updateFramePlacement returns the placement: cheaper than reading data.oMf[id]
        T_world_frame = pin.updateFramePlacement(robot.model, data, self._frame_id)
        if self._target_id is None:
            return self._in_target(T_world_frame)
        return pin.updateFramePlacement(robot.model, data, self._target_id).actInv(T_world_frame)

    def compute_terms(self, robot: RobotModel, q: FloatArray, reference: Reference) -> TaskTerms:
        """Error log(T⁻¹ T*), its Jacobian and the desired rate (see `Task`)."""
        T_ref, nu_ref = self._reference_pose_and_velocity(robot, reference)
        T_model, J_rel = self._model_pose_and_jacobian(robot, q)
        T_current = T_model
        if self.measured and self.name in reference.measurements:
            T_current = as_se3(reference.measurements[self.name], self.name)
        terms = compute_se3_error(T_current, T_ref, J_rel, nu_ref)
        correction = -self._rate_gain * terms.error
        if self._max_correction is not None:
            correction = _limited(correction, *self._max_correction)
        if terms.feedforward is None:  # a fixed reference
            return TaskTerms(terms.error, terms.jacobian, correction)
        return TaskTerms(terms.error, terms.jacobian, correction - terms.feedforward)

    def _model_pose_and_jacobian(
        self, robot: RobotModel, q: FloatArray
    ) -> tuple[pin.SE3, FloatArray]:
        model, data = robot.model, self._model_pass.at(q)
        J_a = pin.getFrameJacobian(model, data, self._frame_id, _LOCAL)
        T_world_a = pin.updateFramePlacement(model, data, self._frame_id)
        if self._target_id is None:
            return self._in_target(T_world_a), J_a
        J_b = pin.getFrameJacobian(model, data, self._target_id, _LOCAL)
        T_b_a = pin.updateFramePlacement(model, data, self._target_id).actInv(T_world_a)
        return T_b_a, relative_body_jacobian(T_b_a.inverse(), J_a, J_b)

    def _reference_pose_and_velocity(
        self, robot: RobotModel, reference: Reference
    ) -> tuple[pin.SE3, FloatArray | None]:
        """T*(t) and its body velocity, None for a fixed reference (it does not move)."""
        fixed = reference.fixed.get(self.name)
        if fixed is not None:  # held where it is, not on the plan
            return self._fixed_reference(fixed), None
        model, data = robot.model, self._reference_pass.at(reference.q, reference.v)
        T_world_a = pin.updateFramePlacement(model, data, self._frame_id)
        nu_a = pin.getFrameVelocity(model, data, self._frame_id, _LOCAL).vector
        if self._target_id is None:
            return self._in_target(T_world_a), nu_a
        T_b_a = pin.updateFramePlacement(model, data, self._target_id).actInv(T_world_a)
        nu_b = pin.getFrameVelocity(model, data, self._target_id, _LOCAL).vector
        return T_b_a, relative_body_velocity(T_b_a.inverse(), nu_a, nu_b)

    def _in_target(self, T_world_a: pin.SE3) -> pin.SE3:
        """A world pose in the world-fixed target frame."""
        return T_world_a if self._T_world_target is None else self._T_world_target.actInv(T_world_a)

    def _fixed_reference(self, fixed: npt.ArrayLike) -> pin.SE3:
        """`fixed` as an SE3, converted once while it stays the same (a sole's, for a plan).

        A cache, not state: the conversion of the same 16 numbers is the same SE3.
        """
        if isinstance(fixed, pin.SE3):
            return fixed
        key = np.asarray(fixed, dtype=np.float64).tobytes()
        if self._fixed is None or self._fixed[0] != key:
            self._fixed = (key, as_se3(fixed, self.name))
        return self._fixed[1]
