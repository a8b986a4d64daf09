"""What a constraint graph is built from: grippers, handles, objects and contact surfaces.

Pure data (no pinocchio): names, kinds and small numbers only, so the graph can be built and
tested with strings. Geometry (frames, poses) is attached later by the planning problem.
"""

from __future__ import annotations

from dataclasses import dataclass

from components.planner.errors import InvalidPlanningInput


@dataclass(frozen=True)
class Gripper:
    """A frame on the robot that can grasp handles (a hand, or a virtual one on a bit tip).

    Attributes:
        name: Gripper name, unique in the spec.
        frame: Robot-model frame of the gripper.
    """

    name: str
    frame: str


@dataclass(frozen=True)
class Handle:
    """A frame on an object that a gripper can grasp.

    Attributes:
        name: Handle name, unique in the spec.
        object: Name of the object the handle is on.
        approach_axis: Unit approach direction in the handle frame: the gripper moves along
            +axis from the pre-grasp to the grasp.
        pregrasp_distance_m: How far back along the axis the pre-grasp is, in metres.
        symmetric: True when the handle is symmetric about its approach axis (a hole):
            rotation of the gripper about that axis is free.
    """

    name: str
    object: str
    approach_axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    pregrasp_distance_m: float = 0.1
    symmetric: bool = False


@dataclass(frozen=True)
class ObjectSpec:
    """An object of the problem.

    Attributes:
        name: Object name, unique in the spec.
        movable: False for a fixed part (its grasps are virtual: no placement, no lift).
        surfaces: Environment contact surfaces the object may be placed on (movable only).
    """

    name: str
    movable: bool = True
    surfaces: tuple[str, ...] = ()


@dataclass(frozen=True)
class GraphSpec:
    """Input of `build_constraint_graph`.

    Attributes:
        grippers: Robot grippers.
        handles: Object handles.
        objects: Objects carrying the handles.
        surfaces: Environment contact surfaces (names).
        rules: Predicates on grasp sets (see `rules.py`); every rule must allow a state.
    """

    grippers: tuple[Gripper, ...]
    handles: tuple[Handle, ...]
    objects: tuple[ObjectSpec, ...]
    surfaces: tuple[str, ...] = ()
    rules: tuple[object, ...] = ()

    def __post_init__(self) -> None:
        _unique("grippers", [g.name for g in self.grippers])
        _unique("handles", [h.name for h in self.handles])
        _unique("objects", [o.name for o in self.objects])
        names = {o.name for o in self.objects}
        for i, handle in enumerate(self.handles):
            if handle.object not in names:
                raise InvalidPlanningInput(
                    f"handles[{i}].object", f"{handle.object!r} not in objects {sorted(names)}"
                )
            if handle.pregrasp_distance_m <= 0.0:
                raise InvalidPlanningInput(f"handles[{i}].pregrasp_distance_m", "must be > 0")
        for i, obj in enumerate(self.objects):
            for surface in obj.surfaces:
                if surface not in self.surfaces:
                    raise InvalidPlanningInput(
                        f"objects[{i}].surfaces", f"{surface!r} not in {list(self.surfaces)}"
                    )

    def handle(self, name: str) -> Handle:
        """The handle called `name`."""
        return next(h for h in self.handles if h.name == name)

    def object(self, name: str) -> ObjectSpec:
        """The object called `name`."""
        return next(o for o in self.objects if o.name == name)


def _unique(field: str, names: list[str]) -> None:
    seen: set[str] = set()
    for i, name in enumerate(names):
        if not name:
            raise InvalidPlanningInput(f"{field}[{i}].name", "empty name")
        if name in seen:
            raise InvalidPlanningInput(f"{field}[{i}].name", f"duplicate name {name!r}")
        seen.add(name)
