"""A stack of constraints evaluated at one configuration, sharing one forward kinematics."""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np
import numpy.typing as npt
import pinocchio as pin


class Residual(NamedTuple):
    """Value and Jacobian of a constraint.

    Attributes:
        error: (m,) residual, zero on the constraint's sub-manifold.
        jacobian: (m, nv) derivative w.r.t. a velocity integrated with `pin.integrate`.
    """

    error: npt.NDArray[np.float64]
    jacobian: npt.NDArray[np.float64]


class Constraint(Protocol):
    """An equality constraint ``error(q) = 0`` on the robot configuration."""

    @property
    def name(self) -> str:
        """Readable name (read-only, so frozen dataclasses satisfy the protocol)."""
        ...

    def compute(self, model: pin.Model, data: pin.Data) -> Residual:
        """Residual at the configuration whose kinematics are in `data`.

        `data` holds `pin.computeJointJacobians` and `pin.updateFramePlacements` results.
        """
        ...


class ConstraintSet:
    """Several constraints solved together (e.g. pre-grasp pose + camera look-at)."""

    def __init__(self, model: pin.Model, constraints: tuple[Constraint, ...]) -> None:
        self.model = model
        self.data = model.createData()
        self.constraints = constraints

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.constraints)

    def compute(self, q: npt.NDArray[np.float64]) -> Residual:
        """Stacked residual at `q` (nq,): error (m,), Jacobian (m, nv)."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        if not self.constraints:
            return Residual(np.zeros(0), np.zeros((0, self.model.nv)))
        parts = [c.compute(self.model, self.data) for c in self.constraints]
        return Residual(
            np.concatenate([p.error for p in parts]), np.vstack([p.jacobian for p in parts])
        )

    def error(self, q: npt.NDArray[np.float64]) -> float:
        """Infinity norm of the stacked residual at `q`."""
        e = self.compute(q).error
        return float(np.max(np.abs(e))) if e.size else 0.0
