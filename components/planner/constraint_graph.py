"""The constraint graph: states keyed by grasp sets, way-point states and typed edges.

`build_constraint_graph(spec)` is a pure function of a `GraphSpec` (STYLE §5.17): no
pinocchio here. The planning problem turns states and edges into numerical constraints.

Edge kinds (read by the controller synthesis):

* ``transit``: a motion in a leaf where no movable object is held,
* ``transfer``: a motion in a leaf holding a movable object,
* ``approach``: pre-grasp -> grasp (or grasp-placement), the gripper moves along the
  handle's approach axis,
* ``retreat``: grasp (or grasp-placement) -> pre-grasp, the reverse motion,
* ``lift``: grasp-placement -> pre-placement, the held object leaves its surface,
* ``place``: pre-placement -> grasp-placement, the held object comes down on its surface.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Literal

from components.planner.errors import PlannerError
from components.planner.graph_spec import GraphSpec

EdgeKind = Literal["transit", "transfer", "approach", "retreat", "lift", "place"]
WaypointKind = Literal["pregrasp", "grasp_placement", "pre_placement"]


@dataclass(frozen=True, order=True)
class Grasp:
    """A gripper holding a handle: the sub-manifold where both frames coincide."""

    gripper: str
    handle: str

    def __str__(self) -> str:
        return f"{self.gripper} grasps {self.handle}"


GraspSet = frozenset[Grasp]


@dataclass(frozen=True)
class State:
    """A node of the graph.

    Attributes:
        name: Unique readable name.
        grasps: The grasps that hold in this state.
        waypoint: None for a main state, else the way-point kind.
        pending: For a way-point, the grasp being made or released.
        surface: For way-points of movable objects, the contact surface involved.
    """

    name: str
    grasps: GraspSet
    waypoint: WaypointKind | None = None
    pending: Grasp | None = None
    surface: str | None = None


@dataclass(frozen=True)
class Edge:
    """A transition between two states that share configurations.

    Attributes:
        name: Unique readable name, ``"<kind>: <source> -> <target>"``.
        kind: See the module docstring.
        source: Source state name.
        target: Target state name.
        grasp: The grasp made or released along the chain (None for loops).
        object: Object of that grasp's handle (None for loops).
        surface: Contact surface for placement edges, else None.
    """

    name: str
    kind: EdgeKind
    source: str
    target: str
    grasp: Grasp | None = None
    object: str | None = None
    surface: str | None = None


@dataclass(frozen=True)
class ConstraintGraph:
    """States (by name, in construction order) and edges of a manipulation problem."""

    spec: GraphSpec
    states: Mapping[str, State]
    edges: tuple[Edge, ...]

    def state_of(self, grasps: GraspSet) -> State:
        """The main state whose grasp set is `grasps`.

        Raises:
            PlannerError: If no such state (forbidden by a rule or an invariant).
        """
        for state in self.states.values():
            if state.waypoint is None and state.grasps == grasps:
                return state
        raise PlannerError(f"no state with grasps {sorted(map(str, grasps))}")

    def edges_from(self, state: str) -> Iterator[Edge]:
        """Edges leaving `state`, in construction order."""
        return (e for e in self.edges if e.source == state)

    def route(self, source: str, target: str) -> tuple[Edge, ...]:
        """Fewest-edge path from `source` to `target` (breadth first, deterministic).

        Raises:
            PlannerError: If `target` cannot be reached.
        """
        previous: dict[str, Edge | None] = {source: None}
        queue = deque([source])
        while queue:
            name = queue.popleft()
            if name == target:
                break
            for edge in self.edges_from(name):
                if edge.target not in previous:
                    previous[edge.target] = edge
                    queue.append(edge.target)
        if target not in previous:
            raise PlannerError(f"state {target!r} unreachable from {source!r}")
        path: list[Edge] = []
        node = target
        while (edge := previous[node]) is not None:
            path.append(edge)
            node = edge.source
        return tuple(reversed(path))


def enumerate_grasp_sets(spec: GraphSpec) -> list[GraspSet]:
    """Every grasp set with each gripper and each handle used at most once, rules allowing.

    Returns:
        Grasp sets, the empty set first, then in gripper-major, handle order.
    """
    found: list[GraspSet] = []

    def extend(index: int, chosen: tuple[Grasp, ...]) -> None:
        if index == len(spec.grippers):
            grasps = frozenset(chosen)
            if all(rule.allows(grasps, spec) for rule in spec.rules):  # type: ignore[attr-defined]
                found.append(grasps)
            return
        extend(index + 1, chosen)
        used = {g.handle for g in chosen}
        for handle in spec.handles:
            if handle.name not in used:
                extend(index + 1, (*chosen, Grasp(spec.grippers[index].name, handle.name)))

    extend(0, ())
    return sorted(found, key=lambda s: (len(s), sorted(s)))


def state_name(grasps: GraspSet) -> str:
    """Readable name of a main state: ``free`` or its grasps joined by ``" & "``."""
    return " & ".join(str(g) for g in sorted(grasps)) if grasps else "free"


def _holds_movable(grasps: GraspSet, spec: GraphSpec) -> bool:
    return any(spec.object(spec.handle(g.handle).object).movable for g in grasps)


def _leaf_kind(grasps: GraspSet, spec: GraphSpec) -> EdgeKind:
    return "transfer" if _holds_movable(grasps, spec) else "transit"


class _Builder:
    def __init__(self, spec: GraphSpec) -> None:
        self.spec = spec
        self.states: dict[str, State] = {}
        self.edges: list[Edge] = []

    def add_state(self, state: State) -> str:
        self.states.setdefault(state.name, state)
        return state.name

    def add_edge(
        self, kind: EdgeKind, source: str, target: str, grasp: Grasp | None, surface: str | None
    ) -> None:
        obj = self.spec.handle(grasp.handle).object if grasp else None
        name = f"{kind}: {source} -> {target}"
        self.edges.append(Edge(name, kind, source, target, grasp, obj, surface))

    def add_chain(self, a: GraspSet, b: GraspSet, grasp: Grasp) -> None:
        """Way-points and edges between main states `a` and `b = a | {grasp}`."""
        spec = self.spec
        na, nb = state_name(a), state_name(b)
        ka, kb = _leaf_kind(a, spec), _leaf_kind(b, spec)
        obj = spec.handle(grasp.handle).object
        held = any(spec.handle(g.handle).object == obj for g in a)
        if not spec.object(obj).movable or held:
            pre = self.add_state(State(f"pregrasp {grasp} | {na}", a, "pregrasp", grasp))
            self.add_edge(ka, na, pre, grasp, None)
            self.add_edge("approach", pre, nb, grasp, None)
            self.add_edge("retreat", nb, pre, grasp, None)
            self.add_edge(ka, pre, na, grasp, None)
            return
        for s in spec.object(obj).surfaces:
            pre = self.add_state(State(f"pregrasp {grasp} on {s} | {na}", a, "pregrasp", grasp, s))
            gp = self.add_state(
                State(f"grasp-placement {grasp} on {s} | {na}", b, "grasp_placement", grasp, s)
            )
            pp = self.add_state(
                State(f"pre-placement {grasp} on {s} | {na}", b, "pre_placement", grasp, s)
            )
            for kind, src, dst in (
                (ka, na, pre),
                ("approach", pre, gp),
                ("lift", gp, pp),
                (kb, pp, nb),
                (kb, nb, pp),
                ("place", pp, gp),
                ("retreat", gp, pre),
                (ka, pre, na),
            ):
                self.add_edge(kind, src, dst, grasp, s)  # type: ignore[arg-type]


def build_constraint_graph(spec: GraphSpec) -> ConstraintGraph:
    """Build the constraint graph of `spec`, with the way-point states of the paper.

    Main states are the allowed grasp sets. Between two main states differing by one grasp,
    a chain through way-points is added: pre-grasp only for a fixed object (virtual grasp)
    or an object already held; pre-grasp, grasp-placement and pre-placement (per contact
    surface) for a placed movable object. Every main state without a virtual grasp gets a
    loop edge (``transit`` or ``transfer``).
    """
    builder = _Builder(spec)
    grasp_sets = enumerate_grasp_sets(spec)
    for grasps in grasp_sets:
        builder.add_state(State(state_name(grasps), grasps))
    allowed = set(grasp_sets)
    for grasps in grasp_sets:
        virtual = any(not spec.object(spec.handle(g.handle).object).movable for g in grasps)
        if not virtual:
            name = state_name(grasps)
            builder.add_edge(_leaf_kind(grasps, spec), name, name, None, None)
    for a in grasp_sets:
        for b in grasp_sets:
            if len(b) == len(a) + 1 and a < b and b in allowed:
                (grasp,) = b - a
                builder.add_chain(a, b, grasp)
    return ConstraintGraph(spec, dict(builder.states), tuple(builder.edges))
