"""Graphviz text of a constraint graph (way-points as hexagons, like the paper's Fig. 4)."""

from __future__ import annotations

from components.planner.constraint_graph import ConstraintGraph

_EDGE_COLOURS = {
    "transit": "black",
    "transfer": "darkgreen",
    "approach": "red",
    "retreat": "red",
    "lift": "blue",
    "place": "blue",
}


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def graph_to_dot(graph: ConstraintGraph) -> str:
    """The graph in the DOT language: one node per state, one arc per edge labelled by kind.

    Returns:
        DOT text, deterministic for a given graph.
    """
    lines = ["digraph constraint_graph {", "  rankdir=LR;"]
    for state in graph.states.values():
        shape = "hexagon" if state.waypoint else "ellipse"
        lines.append(f"  {_quote(state.name)} [shape={shape}];")
    for edge in graph.edges:
        colour = _EDGE_COLOURS[edge.kind]
        lines.append(
            f"  {_quote(edge.source)} -> {_quote(edge.target)} "
            f"[label={_quote(edge.kind)}, color={colour}];"
        )
    lines.append("}")
    return "\n".join(lines) + "\n"
