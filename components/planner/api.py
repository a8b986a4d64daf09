"""Entry points for the orchestrator's ``plan`` and ``graph`` commands."""

from __future__ import annotations

from components.planner.box_flip import plan_box_flip
from components.planner.box_flip_problem import (
    BoxFlipConfig,
    box_flip_graph_spec,
    build_box_flip_problem,
)
from components.planner.config import DEFAULT_CONFIG, PlannerConfig
from components.planner.constraint_graph import ConstraintGraph, build_constraint_graph
from components.planner.errors import InvalidPlanningInput
from components.planner.result import PlanResult
from components.planner.scenario_adapter import build_problem, scenario_graph_spec
from components.planner.search import plan_task
from components.scenario import Scenario
from components.scenario.task import BoxFlipTask


def plan_scenario(
    scenario: Scenario, seed: int, config: PlannerConfig = DEFAULT_CONFIG
) -> PlanResult:
    """Plan the scenario's task, by its kind.

    ``deburring``: every hole in file order, then fold the arm (`plan_task`).
    ``box_flip``: the box turned upside down on its table (`plan_box_flip`, with the
    default `BoxFlipConfig`).

    Args:
        scenario: A loaded scenario.
        seed: Planner seed; the same seed gives the same plan, bit for bit.
        config: Planner settings (of the deburring planner).

    Returns:
        `PlannedPath` or `PlanFailure` (expected failures are data).

    Raises:
        InvalidPlanningInput: If the seed is negative, a deburring scenario has no hole, or
            a box flip is not on Talos.
    """
    if not isinstance(seed, int) or seed < 0:
        raise InvalidPlanningInput("seed", f"must be an int >= 0, got {seed!r}")
    if scenario.task.kind == "box_flip":
        return plan_box_flip(build_box_flip_problem(scenario), seed)
    if not scenario.part.holes:
        raise InvalidPlanningInput("part.holes", "no hole to visit")
    return plan_task(build_problem(scenario, config), seed)


def scenario_graph(scenario: Scenario, config: PlannerConfig = DEFAULT_CONFIG) -> ConstraintGraph:
    """The constraint graph of a scenario (for ``orchestrator graph``)."""
    if isinstance(scenario.task, BoxFlipTask):
        return build_constraint_graph(box_flip_graph_spec(scenario.task, BoxFlipConfig()))
    return build_constraint_graph(scenario_graph_spec(scenario, config))
