"""The planner as a bus component: one `Plan` (or `PlanFailed`) per `PlanRequest`.

Event-driven (period 0): every request in the inbox is answered in order, on
``planner/plan``, stamped with the request's own stamp (the answer belongs to the request's
time, so replay and the FSM's latched input see it at the same logical time, however long
planning took). The scenario travels as TOML text in the request; the planning problem built
from it (model, collision pairs, graph) is cached on the instance per text. A deburring
scenario is planned by `plan_task` (the request's goal may pick holes), a box flip by
`plan_box_flip` (the goal ``["placed"]`` ends the plan with the retreat from the placed box,
without the way back home: reduced runs). The cache is a
pure function of its key, so it changes no output and is not part of the state.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

from bus_schemas import Message, Plan, PlanFailed, PlanRequest
from bus_schemas import PlanPart as PlanPartMsg
from components.planner.box_flip import plan_box_flip
from components.planner.box_flip_problem import BoxFlipProblem, build_box_flip_problem
from components.planner.errors import PlannerError
from components.planner.problem import PlanningProblem
from components.planner.result import PlanFailure, PlannedPath
from components.planner.scenario_adapter import build_problem
from components.planner.search import plan_task
from components.runtime.contract import ComponentError, ComponentSpec, InputSpec, stamp
from components.scenario import Scenario, ScenarioError, parse_scenario_text
from components.trajectory import trajectory_to_msg

SCENARIO_NAME = "scenario_toml"  # stands for the file in scenario error messages
BOX_FLIP_PLACED = ("placed",)  # a box flip's shorter goal: the box placed, the hand retreated


@dataclass(frozen=True)
class PlannerComponentConfig:
    """Attributes: cache_size: planning problems kept (one per distinct scenario text)."""

    cache_size: int = 4

    def __post_init__(self) -> None:
        if self.cache_size < 1:
            raise ComponentError(f"planner config: cache_size must be >= 1, got {self.cache_size}")


@dataclass(frozen=True)
class PlannerState:
    """Attributes: answered: requests answered so far (a counter for traces)."""

    answered: int = 0


def _failed(request: PlanRequest, reason: str, subject: str) -> PlanFailed:
    return PlanFailed(
        header=stamp(request.header.stamp_ns),
        request_id=request.request_id,
        reason=reason,
        subject=subject,
    )


def plan_message(request: PlanRequest, result: PlannedPath) -> Plan:
    """The bus form of a plan answering `request` (parts without the `motion` detail)."""
    return Plan(
        header=stamp(request.header.stamp_ns),
        request_id=request.request_id,
        trajectory=trajectory_to_msg(result.trajectory, result.joint_names),
        parts=tuple(
            PlanPartMsg(
                t_start_s=p.t_start_s,
                t_end_s=p.t_end_s,
                edge=p.edge,
                kind=p.kind,
                gripper=p.gripper,
                handle=p.handle,
                object=p.object,
                surface=p.surface,
            )
            for p in result.parts
        ),
        planning_iterations=result.stats.collision_checks,
    )


def _goal_problem(
    problem: PlanningProblem, goal: tuple[str, ...]
) -> PlanningProblem | tuple[str, str]:
    """`problem` restricted to the goal's holes, in goal order, or (reason, subject)."""
    if not goal:
        return problem
    by_hole = {h.hole: h for h in problem.handles}
    for i, hole in enumerate(goal):
        if hole not in by_hole:
            return f"unknown_hole: goal[{i}] not in {sorted(by_hole)}", hole
        if hole in goal[:i]:
            return f"duplicate_hole: goal[{i}] repeats it", hole
    return replace(problem, handles=tuple(by_hole[h] for h in goal))


class PlannerComponent:
    """Answers plan requests with the manipulation planner (deterministic per request)."""

    Config = PlannerComponentConfig

    def __init__(self, config: PlannerComponentConfig) -> None:
        self.config = config
        self._problems: dict[str, PlanningProblem | BoxFlipProblem] = {}
        self.spec = ComponentSpec(
            name="planner",
            inputs={"fsm/plan_request": InputSpec("async")},
            outputs={"planner/plan": (Plan, PlanFailed)},
            period_ns=0,
        )

    def initial_state(self, seed: int) -> PlannerState:
        del seed  # every random choice is seeded by the request's own seed
        return PlannerState()

    def step(
        self, state: PlannerState, inbox: Sequence[Message], now_ns: int
    ) -> tuple[PlannerState, list[Message]]:
        """Answer every `PlanRequest` of the inbox, in order."""
        del now_ns  # answers carry their request's stamp
        outputs: list[Message] = [self.respond(m) for m in inbox if isinstance(m, PlanRequest)]
        return replace(state, answered=state.answered + len(outputs)), outputs

    def problem_of(self, scenario_toml: str) -> PlanningProblem | BoxFlipProblem:
        """The planning problem of a scenario text (built once per distinct text).

        Raises:
            ScenarioError: If the text does not parse or validate.
            InvalidPlanningInput: If the scenario cannot be turned into a problem.
        """
        problem = self._problems.get(scenario_toml)
        if problem is None:
            problem = _build(parse_scenario_text(scenario_toml, SCENARIO_NAME))
            if len(self._problems) >= self.config.cache_size:
                del self._problems[next(iter(self._problems))]  # oldest first
            self._problems[scenario_toml] = problem
        return problem

    def respond(self, request: PlanRequest) -> Plan | PlanFailed:
        """The answer to one request: a `Plan`, or a `PlanFailed` naming its subject.

        Expected failures are data: a malformed scenario names the field, an unreachable
        hole names the hole, a bad seed or goal names the request field.
        """
        if request.seed < 0:
            return _failed(
                request, f"invalid_request: seed must be >= 0, got {request.seed}", "seed"
            )
        try:
            problem = self.problem_of(request.scenario_toml)
        except ScenarioError as exc:
            return _failed(request, f"invalid_scenario: {exc}", exc.field or SCENARIO_NAME)
        except PlannerError as exc:
            field = getattr(exc, "field", SCENARIO_NAME)
            return _failed(request, f"invalid_scenario: {exc}", field)
        if isinstance(problem, BoxFlipProblem):
            return self._respond_box_flip(request, problem)
        goal = _goal_problem(problem, tuple(request.goal))
        if isinstance(goal, tuple):
            return _failed(request, *goal)
        if not goal.handles:
            return _failed(request, "invalid_scenario: no hole to visit", "part.holes")
        result = plan_task(goal, request.seed)
        if isinstance(result, PlanFailure):
            return _failed(request, f"{result.reason}: {result.detail}", result.subject)
        return plan_message(request, result)

    def _respond_box_flip(self, request: PlanRequest, problem: BoxFlipProblem) -> Plan | PlanFailed:
        goal = tuple(request.goal)
        if goal not in ((), BOX_FLIP_PLACED):
            return _failed(
                request,
                f"invalid_request: a box flip's goal is [] (flip, then back home) or "
                f"{list(BOX_FLIP_PLACED)} (flip, retreat, stay), got {list(goal)}",
                "goal",
            )
        if goal == BOX_FLIP_PLACED:
            problem = replace(problem, config=replace(problem.config, return_home=False))
        result = plan_box_flip(problem, request.seed)
        if isinstance(result, PlanFailure):
            return _failed(request, f"{result.reason}: {result.detail}", result.subject)
        return plan_message(request, result)


def _build(scenario: Scenario) -> PlanningProblem | BoxFlipProblem:
    """The planning problem of a scenario, by its task's kind."""
    if scenario.task.kind == "box_flip":
        return build_box_flip_problem(scenario)
    return build_problem(scenario)
