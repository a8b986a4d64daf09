"""Rules: small predicate objects deciding which grasp sets are states of the graph.

A rule is any object with ``allows(grasps, spec) -> bool``. The structural invariants (a
gripper holds at most one handle, a handle is held by at most one gripper) are not rules:
`build_constraint_graph` always enforces them.
"""

from __future__ import annotations

from dataclasses import dataclass
from fnmatch import fnmatchcase
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from components.planner.constraint_graph import GraspSet
    from components.planner.graph_spec import GraphSpec


class Rule(Protocol):
    """A predicate on grasp sets."""

    def allows(self, grasps: GraspSet, spec: GraphSpec) -> bool:
        """True when `grasps` may be a state of the graph."""
        ...


@dataclass(frozen=True)
class AllowGrasps:
    """Only grasps whose (gripper, handle) names match one of the patterns (fnmatch).

    Attributes:
        patterns: ``(gripper_pattern, handle_pattern)`` pairs, e.g. ``("tool_tip", "hole_*")``.
    """

    patterns: tuple[tuple[str, str], ...]

    def allows(self, grasps: GraspSet, spec: GraphSpec) -> bool:
        del spec
        return all(
            any(
                fnmatchcase(g.gripper, gp) and fnmatchcase(g.handle, hp) for gp, hp in self.patterns
            )
            for g in grasps
        )


@dataclass(frozen=True)
class ForbidGrasps:
    """No grasp whose (gripper, handle) names match one of the patterns (fnmatch)."""

    patterns: tuple[tuple[str, str], ...]

    def allows(self, grasps: GraspSet, spec: GraphSpec) -> bool:
        del spec
        return not any(
            fnmatchcase(g.gripper, gp) and fnmatchcase(g.handle, hp)
            for g in grasps
            for gp, hp in self.patterns
        )


@dataclass(frozen=True)
class MaxGrasps:
    """At most `count` simultaneous grasps."""

    count: int

    def allows(self, grasps: GraspSet, spec: GraphSpec) -> bool:
        del spec
        return len(grasps) <= self.count


@dataclass(frozen=True)
class OneHandlePerObject:
    """An object is held by at most one of its handles at a time (no two-hand holds)."""

    def allows(self, grasps: GraspSet, spec: GraphSpec) -> bool:
        objects = [spec.handle(g.handle).object for g in grasps]
        return len(objects) == len(set(objects))
