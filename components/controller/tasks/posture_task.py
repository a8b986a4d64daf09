"""Posture task: the actuated joints follow the planned positions (paper §III-B c)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from components.controller.tasks.task import Reference, Task, TaskTerms
from components.robot_model import RobotModel

FloatArray = npt.NDArray[np.float64]


class PostureTask(Task):
    """Error e = q_ref[act] − q[act] on the actuated joints (rad or m per joint), eq. (2)."""

    def __init__(self, robot: RobotModel, name: str = "posture", *, gain: float = 1.0) -> None:
        """Build the task.

        Args:
            robot: Robot model; its actuated joints (1-DoF, spec order) are the task's rows.
            name: Task name.
            gain: λ, in 1/s.
        """
        super().__init__(name, gain)
        self._q_index = np.array(robot.actuated_q_index, dtype=np.intp)
        self._v_index = np.array(robot.actuated_v_index, dtype=np.intp)
        self._J = np.zeros((len(self._v_index), robot.model.nv))  # (n_act, nv)
        self._J[np.arange(len(self._v_index)), self._v_index] = -1.0
        self._J.flags.writeable = False  # the same matrix every tick: shared, not copied

    @property
    def dim(self) -> int:
        return len(self._q_index)

    @property
    def linear_rows(self) -> tuple[int, ...]:
        return ()

    @property
    def angular_rows(self) -> tuple[int, ...]:
        return tuple(range(self.dim))

    def compute_terms(self, robot: RobotModel, q: FloatArray, reference: Reference) -> TaskTerms:
        """Error, Jacobian (−selection of the actuated velocities) and desired rate."""
        q_index = self._q_index  # take: cheaper than indexing with an array, the same values
        error = reference.q.take(q_index) - q.take(q_index)
        feedforward = reference.v.take(self._v_index)
        return TaskTerms(error, self._J, -self.gain * error - feedforward)
