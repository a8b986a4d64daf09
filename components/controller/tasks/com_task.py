"""Centre-of-mass task (humanoid quasi-static balance, with the feet tasks)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.controller.errors import InvalidControllerConfig
from components.controller.tasks.model_pass import ModelPass, ReferencePass
from components.controller.tasks.task import Reference, Task, TaskTerms
from components.robot_model import RobotModel

FloatArray = npt.NDArray[np.float64]

_VELOCITY = pin.KinematicLevel.VELOCITY


class ComTask(Task):
    """Error e = c(q_ref) − c(q) on the selected world axes (m), eq. (2)."""

    def __init__(
        self,
        robot: RobotModel,
        name: str = "com",
        *,
        axes: tuple[int, ...] = (0, 1, 2),
        gain: float = 1.0,
        model_pass: ModelPass | None = None,
        reference_pass: ReferencePass | None = None,
    ) -> None:
        """Build the task.

        Args:
            robot: Robot model (free-flyer root for a humanoid).
            name: Task name.
            axes: World axes controlled (0 = x, 1 = y, 2 = z); (0, 1) for balance only.
            gain: λ, in 1/s.
            model_pass: The kinematics pass at q shared with the controller's pose tasks;
                one of its own when None.
            reference_pass: The pass at (q_ref, v_ref) shared likewise.
        """
        super().__init__(name, gain)
        if not axes or any(a not in (0, 1, 2) for a in axes) or len(set(axes)) != len(axes):
            raise InvalidControllerConfig(f"task {name!r}: axes must be distinct in 0..2: {axes}")
        # a slice where the axes are consecutive (the usual (0, 1)): cheaper than an index array
        first = axes[0]
        consecutive = tuple(axes) == tuple(range(first, first + len(axes)))
        self._axes: slice | npt.NDArray[np.intp] = (
            slice(first, first + len(axes)) if consecutive else np.array(axes, dtype=np.intp)
        )
        self._dim = len(axes)
        self._model_pass = ModelPass(robot.model) if model_pass is None else model_pass
        self._reference_pass = (
            ReferencePass(robot.model) if reference_pass is None else reference_pass
        )

    @property
    def dim(self) -> int:
        return self._dim

    def compute_terms(self, robot: RobotModel, q: FloatArray, reference: Reference) -> TaskTerms:
        """Error, Jacobian (−J_com) and desired rate."""
        model, axes = robot.model, self._axes
        planned = self._reference_pass.at(reference.q, reference.v)
        pin.centerOfMass(model, planned, _VELOCITY, False)  # from the pass's kinematics
        com_ref = planned.com[0][axes].copy()  # copies: views of pinocchio's vectors
        feedforward = planned.vcom[0][axes].copy()
        data = self._model_pass.at(q)
        J_com = pin.jacobianCenterOfMass(model, data, True)  # also data.com[0], at q
        error = com_ref - data.com[0][axes]
        return TaskTerms(error, -J_com[axes], -self.gain * error - feedforward)
