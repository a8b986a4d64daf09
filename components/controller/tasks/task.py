"""The task interface: an error e(q, t), its Jacobian, and the error rate the controller asks for.

Conventions (paper eqs. (1)–(4)): a task maps a configuration to a value T(q); its reference is
its value along the plan, T*(t) = T(q_ref(t)); the error is e = log(T(q)⁻¹ T*) on SE(3) and
e = T* − T(q) on Rⁿ. The controller asks for J u = ė*, where

    ė* = −λ e − ∂e/∂t,

∂e/∂t being the feed-forward computed from the plan's velocity v_ref(t) at fixed q. Along an
exactly followed plan (q = q_ref, u = v_ref) every error stays at zero.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from types import MappingProxyType
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.controller.errors import InvalidControllerConfig
from components.robot_model import RobotModel

FloatArray = npt.NDArray[np.float64]

_NO_MEASUREMENTS: Mapping[str, FloatArray | pin.SE3] = MappingProxyType({})


class Reference(NamedTuple):
    """What the tasks are compared with at time t.

    Attributes:
        q: Planned configuration q_ref(t), (nq,).
        v: Planned velocity v_ref(t) in the model's velocity layout, (nv,).
        measurements: Measured task values by task name (relative poses, as 4x4 homogeneous
            matrices or `pin.SE3`), already propagated to the current time. A measured task
            without an entry here falls back to its kinematic model value.
        fixed: Reference values that do not follow the plan, by task name (pose tasks only,
            4x4 or `pin.SE3`): the soles of a standing humanoid, held where they stand. Such
            a task's reference velocity is zero.
    """

    q: FloatArray
    v: FloatArray
    measurements: Mapping[str, FloatArray | pin.SE3] = _NO_MEASUREMENTS
    fixed: Mapping[str, FloatArray | pin.SE3] = _NO_MEASUREMENTS


class TaskTerms(NamedTuple):
    """Everything the QP needs from one task at one tick.

    Attributes:
        error: e, (m,), in the task's units (m and rad for poses).
        jacobian: ∂e/∂q w.r.t. the model velocity v, (m, nv).
        desired_rate: ė* = −λ e − ∂e/∂t, (m,), task units per second.
    """

    error: FloatArray
    jacobian: FloatArray
    desired_rate: FloatArray


class Task(ABC):
    """A control task. Subclasses live one per module in this package.

    A task is built once for one robot (frame ids resolved, scratch buffers allocated) and is
    read-only afterwards: its methods are pure functions of their arguments.

    Attributes:
        name: Unique name within a controller (used for errors and measurements).
        gain: λ, in 1/s: the error decays as exp(−λ t) when the task is feasible.
        measured: Whether the task's current value comes from a sensor (see `Reference`).
    """

    measured: bool = False

    def __init__(self, name: str, gain: float) -> None:
        if not np.isfinite(gain) or gain < 0.0:
            raise InvalidControllerConfig(f"task {name!r}: gain must be finite and >= 0: {gain}")
        self.name = name
        self.gain = float(gain)

    @property
    @abstractmethod
    def dim(self) -> int:
        """Number of rows m of the error."""

    @property
    def linear_rows(self) -> tuple[int, ...]:
        """Rows of the error that are lengths (m); reported as the linear error norm."""
        return tuple(range(self.dim))

    @property
    def angular_rows(self) -> tuple[int, ...]:
        """Rows of the error that are angles (rad); reported as the angular error norm."""
        return ()

    @property
    def row_weights(self) -> FloatArray:
        """Weight of each row in the QP (1 by default; 0 removes a row from the objective)."""
        return np.ones(self.dim)

    def compute_error(self, robot: RobotModel, q: FloatArray, reference: Reference) -> FloatArray:
        """Task error e(q, t), (m,)."""
        return self.compute_terms(robot, q, reference).error

    def compute_jacobian(
        self, robot: RobotModel, q: FloatArray, reference: Reference
    ) -> FloatArray:
        """Jacobian ∂e/∂q w.r.t. the model velocity (e(integrate(q, δv)) ≈ e + J δv), (m, nv)."""
        return self.compute_terms(robot, q, reference).jacobian

    def compute_desired_rate(
        self, robot: RobotModel, q: FloatArray, reference: Reference
    ) -> FloatArray:
        """Desired error rate ė* = −λ e − ∂e/∂t, (m,)."""
        return self.compute_terms(robot, q, reference).desired_rate

    @abstractmethod
    def compute_terms(self, robot: RobotModel, q: FloatArray, reference: Reference) -> TaskTerms:
        """Error, Jacobian and desired rate with one kinematics pass.

        Args:
            robot: The robot the task was built for.
            q: Current configuration, (nq,).
            reference: The plan at the current time (and measurements for measured tasks).
        """
