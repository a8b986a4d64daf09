"""The planner component: requests in, Plan or PlanFailed out, deterministic, failures as data."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from bus_schemas import Header, Plan, PlanFailed, PlanRequest, decode, encode
from components.planner import PlannedPath, build_problem, plan_task
from components.planner.component import PlannerComponent, PlannerComponentConfig
from components.runtime.loader import build_component
from components.runtime.stepping import Stepper
from components.scenario import load_scenario
from components.trajectory import trajectory_from_msg
from tests.unit.planner.conftest import SCENARIO

SEED = 2
STAMP_NS = 5_000_000
# A small wall 6 cm in front of hole h3 (world y 0.1 m, z 0.9 m): only h3 is blocked.
WALL_AT_H3 = """
[[obstacles]]
name = "wall"
size_m = [0.02, 0.06, 0.06]
pose = { xyz_m = [2.14, 0.1, 0.9] }
"""


@pytest.fixture(scope="module")
def text() -> str:
    return SCENARIO.read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def component() -> PlannerComponent:
    return PlannerComponent(PlannerComponentConfig())


def _request(text: str, seed: int = SEED, goal: tuple[str, ...] = ()) -> PlanRequest:
    return PlanRequest(
        header=Header(stamp_ns=STAMP_NS, seq=4, source="fsm"),
        request_id=11,
        scenario_toml=text,
        seed=seed,
        goal=goal,
    )


@pytest.fixture(scope="module")
def plan(component: PlannerComponent, text: str) -> Plan:
    state = component.initial_state(0)
    state, outputs = component.step(state, [_request(text)], now_ns=STAMP_NS + 7)
    assert state.answered == 1 and len(outputs) == 1
    assert isinstance(outputs[0], Plan), outputs[0]
    return outputs[0]


def test_plan_parts_cover_the_trajectory_contiguously(plan: Plan) -> None:
    assert plan.header.stamp_ns == STAMP_NS and plan.request_id == 11
    times = trajectory_from_msg(plan.trajectory).times_s
    assert plan.parts[0].t_start_s == 0.0
    assert plan.parts[-1].t_end_s == pytest.approx(float(times[-1]), abs=1e-12)
    for a, b in itertools.pairwise(plan.parts):
        assert a.t_end_s == b.t_start_s and a.t_end_s > a.t_start_s
    assert np.all(np.diff(times) > 0.0)
    assert [p.handle for p in plan.parts if p.kind == "approach"] == [
        f"part/h{i}" for i in range(1, 5)
    ]


def test_decoded_trajectory_evaluates_like_the_planners_own(plan: Plan) -> None:
    problem = build_problem(load_scenario(SCENARIO))  # built from the file, not the text
    own = plan_task(problem, SEED)
    assert isinstance(own, PlannedPath)
    message = decode(encode(plan), "planner/plan", Plan)
    decoded = trajectory_from_msg(message.trajectory)
    assert tuple(message.trajectory.joint_names) == own.joint_names
    for name in ("times_s", "q", "v"):
        assert getattr(decoded, name).tobytes() == getattr(own.trajectory, name).tobytes()
    for t in np.linspace(0.0, own.trajectory.duration_s, 97):
        q0, v0 = own.trajectory.evaluate(problem.model, float(t))
        q1, v1 = decoded.evaluate(problem.model, float(t))
        assert np.array_equal(q0, q1) and np.array_equal(v0, v1)
    assert [(p.t_start_s, p.t_end_s, p.edge, p.kind) for p in message.parts] == [
        (p.t_start_s, p.t_end_s, p.edge, p.kind) for p in own.parts
    ]


def test_same_request_twice_gives_identical_bytes(
    component: PlannerComponent, text: str, plan: Plan
) -> None:
    again = component.respond(_request(text))
    assert encode(again) == encode(plan)
    fresh = PlannerComponent(PlannerComponentConfig()).respond(_request(text))  # no cache
    assert encode(fresh) == encode(plan)


def test_blocked_hole_is_a_plan_failed_naming_it(component: PlannerComponent, text: str) -> None:
    answer = component.respond(_request(text + WALL_AT_H3))
    assert isinstance(answer, PlanFailed)
    assert answer.subject == "h3" and answer.header.stamp_ns == STAMP_NS
    assert answer.reason.split(":")[0] in ("approach_blocked", "in_collision")


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda t: t.replace("diameter_m = 0.010", 'diameter_m = "wide"', 1), "part.holes[0]"),
        (lambda t: t.replace("[camera]", "[camera"), "scenario_toml"),
        (lambda t: t.replace('name = "h2"', "name = 2"), "part.holes[1].name"),
    ],
)
def test_malformed_scenario_is_a_plan_failed_naming_the_field(
    component: PlannerComponent, text: str, edit, field: str
) -> None:
    answer = component.respond(_request(edit(text)))
    assert isinstance(answer, PlanFailed)
    assert answer.subject.startswith(field) and answer.reason.startswith("invalid_scenario")


def test_goal_restricts_the_holes(component: PlannerComponent, text: str) -> None:
    answer = component.respond(_request(text, goal=("h4", "h2")))
    assert isinstance(answer, Plan)
    assert [p.handle for p in answer.parts if p.kind == "approach"] == ["part/h4", "part/h2"]
    unknown = component.respond(_request(text, goal=("h9",)))
    assert isinstance(unknown, PlanFailed) and unknown.subject == "h9"
    bad_seed = component.respond(_request(text, seed=-1))
    assert isinstance(bad_seed, PlanFailed) and bad_seed.subject == "seed"


def test_graph_entry_builds_and_steps_through_the_runtime(text: str) -> None:
    component = build_component("components.planner.component:PlannerComponent", {})
    assert component.spec.name == "planner" and component.spec.period_ns == 0
    stepper = Stepper(component)
    result = stepper.run(component.initial_state(0), [("fsm/plan_request", _request("x"))], 9)
    [(topic, message)] = result.published
    assert topic == "planner/plan" and isinstance(message, PlanFailed)
    assert message.header.source == "planner" and message.header.stamp_ns == STAMP_NS
    with pytest.raises(Exception, match="cache_size"):
        PlannerComponentConfig(cache_size=0)
