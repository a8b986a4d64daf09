"""Routes of the box flip through the constraint graph, in the order the search tries them.

A route is a sequence of holds; a hold is a cycle ``free -> ... -> free`` through a main
state holding the box, read off the graph (`ConstraintGraph.route`), so its edges carry the
graph's names and kinds. Three families, tried in this order:

* one hand: one hold, one gripper on one handle (a wrist turn carries the flip);
* regrasp: two holds by different grippers, the box put down in between on an intermediate
  placement (the search samples it), e.g. when the start is in one hand's reach only and the
  goal in the other's. Regrasps by the same gripper on another handle are not enumerated;
* two hands: one hold by both grippers (a closed kinematic chain).

Within a family, grasps of the hand on the handle of its own side come before crossed
grasps, then by name. Pure data: no pinocchio here.
"""

from __future__ import annotations

from itertools import permutations
from typing import NamedTuple

from components.planner.constraint_graph import ConstraintGraph, Edge, Grasp


class Hold(NamedTuple):
    """The box held from a placement to the next.

    Attributes:
        grasps: The grasps holding the box.
        to_hold: Edges from ``free`` to the holding state (transit, approach, lift, transfer).
        from_hold: Edges from the holding state back to ``free`` (transfer, place, retreat,
            transit).
    """

    grasps: tuple[Grasp, ...]
    to_hold: tuple[Edge, ...]
    from_hold: tuple[Edge, ...]


class Route(NamedTuple):
    """A way to flip the box.

    Attributes:
        name: Readable name (``one hand: left grasps box/left``).
        family: ``one hand``, ``regrasp`` or ``two hands``.
        holds: The holds, in order (two for a regrasp, one otherwise).
    """

    name: str
    family: str
    holds: tuple[Hold, ...]


FAMILIES = ("one hand", "regrasp", "two hands")


def _side_rank(grasps: tuple[Grasp, ...]) -> int:
    return sum(not g.handle.endswith("/" + g.gripper) for g in grasps)


def _holds(graph: ConstraintGraph) -> list[tuple[str, Hold]]:
    holds = []
    for state in graph.states.values():
        if state.waypoint is not None or not state.grasps:
            continue
        grasps = tuple(sorted(state.grasps))
        hold = Hold(grasps, graph.route("free", state.name), graph.route(state.name, "free"))
        holds.append((state.name, hold))
    return holds


def box_flip_routes(graph: ConstraintGraph) -> tuple[Route, ...]:
    """Every route of `graph`: one hand, regrasps, two hands; same-side grasps first."""
    holds = _holds(graph)
    single = [(name, h) for name, h in holds if len(h.grasps) == 1]
    routes = [Route(f"one hand: {name}", "one hand", (h,)) for name, h in single]
    routes += [
        Route(f"regrasp: {na}, then {nb}", "regrasp", (a, b))
        for (na, a), (nb, b) in permutations(single, 2)
        if a.grasps[0].gripper != b.grasps[0].gripper
    ]
    routes += [Route(f"two hands: {name}", "two hands", (h,)) for name, h in holds
               if len(h.grasps) > 1]  # fmt: skip

    def order(route: Route) -> tuple[int, int, str]:
        rank = sum(_side_rank(h.grasps) for h in route.holds)
        return FAMILIES.index(route.family), rank, route.name

    return tuple(sorted(routes, key=order))
