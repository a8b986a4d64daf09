"""Finite-difference check of constraint Jacobians, shared by the constraint tests."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.constraints import ConstraintSet


def assert_jacobian_matches_finite_differences(
    cs: ConstraintSet, q: npt.NDArray[np.float64], h: float = 1e-7
) -> None:
    """Central differences along each velocity direction, integrated with `pin.integrate`."""
    model = cs.model
    _error, J = cs.compute(q)
    J_fd = np.zeros_like(J)
    for k in range(model.nv):
        dv = np.zeros(model.nv)
        dv[k] = h
        J_fd[:, k] = (
            cs.compute(pin.integrate(model, q, dv)).error
            - cs.compute(pin.integrate(model, q, -dv)).error
        ) / (2 * h)
    assert np.max(np.abs(J - J_fd)) < 1e-5 * max(1.0, np.max(np.abs(J)))
