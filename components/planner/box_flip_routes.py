"""Routes of the box flip through the constraint graph, in the order the search tries them.

A route is a cycle ``free -> ... -> free`` through main states holding the box, read off
the graph (`ConstraintGraph.route`), so its edges carry the graph's names and kinds. One-hand
routes (a wrist turn carries the flip) come first, the hand on the handle of its own side
before crossed grasps; two-hand routes follow. Pure data: no pinocchio here.
"""

from __future__ import annotations

from typing import NamedTuple

from components.planner.constraint_graph import ConstraintGraph, Edge, Grasp


class Route(NamedTuple):
    """A way to flip the box.

    Attributes:
        name: Readable name (``one hand: left grasps box/left``).
        grasps: The grasps holding the box while it turns.
        to_hold: Edges from ``free`` to the holding state (transit, approach, lift, transfer).
        from_hold: Edges from the holding state back to ``free`` (transfer, place, retreat,
            transit).
    """

    name: str
    grasps: tuple[Grasp, ...]
    to_hold: tuple[Edge, ...]
    from_hold: tuple[Edge, ...]


def _side_rank(grasps: tuple[Grasp, ...]) -> int:
    return sum(not g.handle.endswith("/" + g.gripper) for g in grasps)


def box_flip_routes(graph: ConstraintGraph) -> tuple[Route, ...]:
    """Every route of `graph`, one-hand first, same-side grasps first, then by name."""
    routes = []
    for state in graph.states.values():
        if state.waypoint is not None or not state.grasps:
            continue
        grasps = tuple(sorted(state.grasps))
        kind = "one hand" if len(grasps) == 1 else "two hands"
        routes.append(
            Route(
                f"{kind}: {state.name}",
                grasps,
                graph.route("free", state.name),
                graph.route(state.name, "free"),
            )
        )
    return tuple(sorted(routes, key=lambda r: (len(r.grasps), _side_rank(r.grasps), r.name)))
