"""Numerical constraints on robot configurations, evaluated with pinocchio."""

from components.planner.constraints.balance import (
    CenterOfMassConstraint,
    fixed_frame_constraint,
    quasi_static_balance_constraints,
    support_margin,
)
from components.planner.constraints.constraint_set import Constraint, ConstraintSet
from components.planner.constraints.look_at import LookAtConstraint
from components.planner.constraints.relative_pose import (
    RelativePoseConstraint,
    compute_leaf_constraint,
    grasp_constraint,
    placement_constraint,
    pregrasp_constraint,
)

__all__ = [
    "CenterOfMassConstraint",
    "Constraint",
    "ConstraintSet",
    "LookAtConstraint",
    "RelativePoseConstraint",
    "compute_leaf_constraint",
    "fixed_frame_constraint",
    "grasp_constraint",
    "placement_constraint",
    "pregrasp_constraint",
    "quasi_static_balance_constraints",
    "support_margin",
]
