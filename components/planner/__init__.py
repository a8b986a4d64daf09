"""Manipulation planner: constraint graph, projection, OMPL in leaves, a plan cut into parts.

Public API::

    plan_scenario(scenario, seed) -> PlannedPath | PlanFailure
    scenario_graph(scenario) -> ConstraintGraph;  graph_to_dot(graph) -> str
    build_constraint_graph(GraphSpec) -> ConstraintGraph   (pure data)
    build_problem(scenario) -> PlanningProblem;  plan_task(problem, seed) -> PlanResult
    Trajectory.evaluate(model, t) -> (q, v)

The bus component is `components.planner.component.PlannerComponent` (not imported here, so
the library stays free of the runtime): ``fsm/plan_request`` in, ``planner/plan`` out.
"""

from components.planner.api import plan_scenario, scenario_graph
from components.planner.config import PlannerConfig
from components.planner.constraint_graph import (
    ConstraintGraph,
    Edge,
    Grasp,
    State,
    build_constraint_graph,
)
from components.planner.errors import InvalidPlanningInput, PlannerError
from components.planner.graph_dot import graph_to_dot
from components.planner.graph_spec import GraphSpec, Gripper, Handle, ObjectSpec
from components.planner.problem import PlanningProblem
from components.planner.result import PlanFailure, PlannedPath, PlanPart, PlanResult, PlanStats
from components.planner.scenario_adapter import build_problem
from components.planner.search import plan_task
from components.trajectory import Trajectory, TrajectoryPoint

__all__ = [
    "ConstraintGraph",
    "Edge",
    "GraphSpec",
    "Grasp",
    "Gripper",
    "Handle",
    "InvalidPlanningInput",
    "ObjectSpec",
    "PlanFailure",
    "PlanPart",
    "PlanResult",
    "PlanStats",
    "PlannedPath",
    "PlannerConfig",
    "PlannerError",
    "PlanningProblem",
    "State",
    "Trajectory",
    "TrajectoryPoint",
    "build_constraint_graph",
    "build_problem",
    "graph_to_dot",
    "plan_scenario",
    "plan_task",
    "scenario_graph",
]
