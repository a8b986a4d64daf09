"""The planner's exceptions: one root, `PlannerError`, and a field-naming input error."""

from __future__ import annotations


class PlannerError(Exception):
    """Root of every exception raised by the planner package."""


class InvalidPlanningInput(PlannerError):
    """An input of the planner is malformed; `field` names it (dotted path)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field
