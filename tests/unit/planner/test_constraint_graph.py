"""The constraint graph as pure data: Figs. 3-4 of the paper and the deburring graph."""

from __future__ import annotations

import pytest

from components.planner.constraint_graph import Grasp, build_constraint_graph
from components.planner.errors import InvalidPlanningInput, PlannerError
from components.planner.graph_dot import graph_to_dot
from components.planner.graph_spec import GraphSpec, Gripper, Handle, ObjectSpec
from components.planner.rules import AllowGrasps


def _box_spec() -> GraphSpec:
    return GraphSpec(
        grippers=(Gripper("hand", "hand_frame"),),
        handles=(Handle("box/handle", "box"),),
        objects=(ObjectSpec("box", movable=True, surfaces=("table",)),),
        surfaces=("table",),
    )


def _deburring_spec(n: int = 4) -> GraphSpec:
    return GraphSpec(
        grippers=(Gripper("tool_tip", "drill_tip"),),
        handles=tuple(Handle(f"hole_{i}", "part", symmetric=True) for i in range(n)),
        objects=(ObjectSpec("part", movable=False),),
    )


def test_one_gripper_one_handle_graph_has_paper_states() -> None:
    graph = build_constraint_graph(_box_spec())
    main = [s.name for s in graph.states.values() if s.waypoint is None]
    waypoints = sorted(s.waypoint for s in graph.states.values() if s.waypoint)
    assert main == ["free", "hand grasps box/handle"]
    assert waypoints == ["grasp_placement", "pre_placement", "pregrasp"]


def test_one_gripper_one_handle_edges_have_kinds() -> None:
    graph = build_constraint_graph(_box_spec())
    kinds = sorted(e.kind for e in graph.edges)
    assert kinds == sorted(
        [
            "transit",
            "transfer",
            "transit",
            "approach",
            "lift",
            "transfer",
            "transfer",
            "place",
            "retreat",
            "transit",
        ]
    )
    approach = next(e for e in graph.edges if e.kind == "approach")
    assert graph.states[approach.source].waypoint == "pregrasp"
    assert graph.states[approach.target].waypoint == "grasp_placement"
    assert approach.grasp == Grasp("hand", "box/handle")
    assert approach.surface == "table"
    place = next(e for e in graph.edges if e.kind == "place")
    assert graph.states[place.source].waypoint == "pre_placement"


def test_route_free_to_grasp_goes_through_every_waypoint() -> None:
    graph = build_constraint_graph(_box_spec())
    route = graph.route("free", "hand grasps box/handle")
    assert [e.kind for e in route] == ["transit", "approach", "lift", "transfer"]


def test_deburring_graph_has_virtual_grasps_per_hole() -> None:
    graph = build_constraint_graph(_deburring_spec(4))
    assert len(graph.states) == 1 + 4 + 4  # free, 4 grasps, 4 pre-grasps
    assert not any(
        s.waypoint in ("grasp_placement", "pre_placement") for s in graph.states.values()
    )
    assert sum(e.kind == "approach" for e in graph.edges) == 4
    assert sum(e.kind == "retreat" for e in graph.edges) == 4
    # no loop edge in a grasp of the fixed part: the tool must not wander in the hole
    loops = [e for e in graph.edges if e.source == e.target]
    assert [e.source for e in loops] == ["free"]


def test_deburring_route_between_holes() -> None:
    graph = build_constraint_graph(_deburring_spec(2))
    route = graph.route("tool_tip grasps hole_0", "tool_tip grasps hole_1")
    assert [e.kind for e in route] == ["retreat", "transit", "transit", "approach"]
    assert route[-1].grasp == Grasp("tool_tip", "hole_1")


def test_allow_rule_removes_states() -> None:
    spec = _deburring_spec(3)
    spec = GraphSpec(
        spec.grippers, spec.handles, spec.objects, rules=(AllowGrasps((("*", "hole_1"),)),)
    )
    graph = build_constraint_graph(spec)
    assert [s.name for s in graph.states.values() if s.waypoint is None] == [
        "free",
        "tool_tip grasps hole_1",
    ]
    with pytest.raises(PlannerError):
        graph.state_of(frozenset({Grasp("tool_tip", "hole_0")}))


def test_two_grippers_never_share_a_handle() -> None:
    spec = GraphSpec(
        grippers=(Gripper("left", "l"), Gripper("right", "r")),
        handles=(Handle("h", "box"),),
        objects=(ObjectSpec("box", surfaces=("table",)),),
        surfaces=("table",),
    )
    graph = build_constraint_graph(spec)
    assert all(len(s.grasps) <= 1 for s in graph.states.values())


def test_bad_spec_names_the_field() -> None:
    with pytest.raises(InvalidPlanningInput) as err:
        GraphSpec(grippers=(), handles=(Handle("h", "nothing"),), objects=())
    assert err.value.field == "handles[0].object"


def test_dot_is_deterministic_and_shows_waypoints() -> None:
    dot = graph_to_dot(build_constraint_graph(_box_spec()))
    assert dot == graph_to_dot(build_constraint_graph(_box_spec()))
    assert dot.count("hexagon") == 3
    assert '"approach"' in dot
