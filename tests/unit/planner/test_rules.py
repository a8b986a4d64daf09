"""Each rule on its own."""

from __future__ import annotations

from components.planner.constraint_graph import Grasp
from components.planner.graph_spec import GraphSpec, Gripper, Handle, ObjectSpec
from components.planner.rules import AllowGrasps, ForbidGrasps, MaxGrasps, OneHandlePerObject

SPEC = GraphSpec(
    grippers=(Gripper("left", "l"), Gripper("right", "r")),
    handles=(Handle("box/a", "box"), Handle("box/b", "box"), Handle("cup/a", "cup")),
    objects=(ObjectSpec("box"), ObjectSpec("cup")),
)
LA, RB, RC = Grasp("left", "box/a"), Grasp("right", "box/b"), Grasp("right", "cup/a")


def test_allow_grasps_matches_patterns() -> None:
    rule = AllowGrasps((("left", "box/*"),))
    assert rule.allows(frozenset({LA}), SPEC)
    assert not rule.allows(frozenset({LA, RC}), SPEC)
    assert rule.allows(frozenset(), SPEC)


def test_forbid_grasps_matches_patterns() -> None:
    rule = ForbidGrasps((("right", "cup/*"),))
    assert rule.allows(frozenset({LA, RB}), SPEC)
    assert not rule.allows(frozenset({RC}), SPEC)


def test_max_grasps() -> None:
    assert MaxGrasps(1).allows(frozenset({LA}), SPEC)
    assert not MaxGrasps(1).allows(frozenset({LA, RC}), SPEC)


def test_one_handle_per_object() -> None:
    rule = OneHandlePerObject()
    assert rule.allows(frozenset({LA, RC}), SPEC)
    assert not rule.allows(frozenset({LA, RB}), SPEC)
