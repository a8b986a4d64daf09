"""Entry points for the orchestrator's ``plan`` and ``graph`` commands."""

from __future__ import annotations

from components.planner.config import DEFAULT_CONFIG, PlannerConfig
from components.planner.constraint_graph import ConstraintGraph, build_constraint_graph
from components.planner.errors import InvalidPlanningInput
from components.planner.result import PlanResult
from components.planner.scenario_adapter import build_problem, scenario_graph_spec
from components.planner.search import plan_task
from components.scenario import Scenario


def plan_scenario(
    scenario: Scenario, seed: int, config: PlannerConfig = DEFAULT_CONFIG
) -> PlanResult:
    """Plan the scenario's task (every hole in file order, then fold the arm).

    Args:
        scenario: A loaded scenario.
        seed: Planner seed; the same seed gives the same plan, bit for bit.
        config: Planner settings.

    Returns:
        `PlannedPath` or `PlanFailure` (expected failures are data).

    Raises:
        InvalidPlanningInput: If the seed is negative or the scenario has no hole.
    """
    if not isinstance(seed, int) or seed < 0:
        raise InvalidPlanningInput("seed", f"must be an int >= 0, got {seed!r}")
    if not scenario.part.holes:
        raise InvalidPlanningInput("part.holes", "no hole to visit")
    return plan_task(build_problem(scenario, config), seed)


def scenario_graph(scenario: Scenario, config: PlannerConfig = DEFAULT_CONFIG) -> ConstraintGraph:
    """The constraint graph of a scenario (for ``orchestrator graph``)."""
    return build_constraint_graph(scenario_graph_spec(scenario, config))
