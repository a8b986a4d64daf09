"""Bodies of ``python -m orchestrator plan`` and ``python -m orchestrator graph``.

``plan`` answers the same request the FSM sends, through the planner component's own
`respond` (so the file holds exactly what a run's ``planner/plan`` would carry), prints the
parts and writes the encoded `Plan` message (msgpack). ``graph`` writes the scenario's
constraint graph in the DOT language.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import msgspec

from bus_schemas import Header, PlanFailed, PlanPart, PlanRequest, encode


def format_parts(parts: Sequence[PlanPart]) -> str:
    """The parts as a table: index, edge, kind, start and duration (seconds)."""
    width = max([len("edge"), *(len(p.edge) for p in parts)])
    lines = [f"{'#':>3}  {'edge':<{width}}  {'kind':<9} {'start_s':>8} {'duration_s':>10}"]
    lines += [
        f"{i:>3}  {p.edge:<{width}}  {p.kind:<9} {p.t_start_s:>8.3f} "
        f"{p.t_end_s - p.t_start_s:>10.3f}"
        for i, p in enumerate(parts)
    ]
    return "\n".join(lines)


def _read_scenario(scenario_path: Path) -> str | None:
    """The scenario text, validated as a file (errors name the file); None after an error."""
    from components.scenario import ScenarioError, load_scenario

    try:
        load_scenario(scenario_path)
        return Path(scenario_path).read_text(encoding="utf-8")
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return None


def plan_command(scenario_path: Path, out_path: Path, seed: int) -> int:
    """Plan a scenario file's task and write the `Plan` message to `out_path`.

    Args:
        scenario_path: A scenario TOML file.
        out_path: Where the msgpack-encoded `Plan` goes (not written on failure).
        seed: Planner seed.

    Returns:
        0 on success; 1 when the scenario is invalid or the planner fails (printed).
    """
    from components.planner.component import PlannerComponent, PlannerComponentConfig

    text = _read_scenario(scenario_path)
    if text is None:
        return 1
    request = PlanRequest(
        header=Header(stamp_ns=0, seq=0, source="orchestrator"),
        request_id=0,
        scenario_toml=text,
        seed=seed,
    )
    answer = PlannerComponent(PlannerComponentConfig()).respond(request)
    answer = msgspec.structs.replace(answer, header=Header(stamp_ns=0, seq=0, source="planner"))
    if isinstance(answer, PlanFailed):
        print(f"plan failed: {answer.subject}: {answer.reason}", file=sys.stderr)
        return 1
    payload = encode(answer)
    Path(out_path).write_bytes(payload)
    duration = answer.parts[-1].t_end_s if answer.parts else 0.0
    print(format_parts(answer.parts))
    print(
        f"{len(answer.parts)} parts, {duration:.2f} s, {answer.planning_iterations} collision "
        f"checks; wrote {out_path} ({len(payload)} bytes)"
    )
    return 0


def graph_command(scenario_path: Path, out_path: Path) -> int:
    """Write the constraint graph of a scenario file as DOT text to `out_path`.

    Returns:
        0 on success; 1 when the scenario is invalid (printed).
    """
    from components.planner import graph_to_dot, scenario_graph
    from components.scenario import ScenarioError, load_scenario

    try:
        graph = scenario_graph(load_scenario(scenario_path))
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    Path(out_path).write_text(graph_to_dot(graph), encoding="utf-8")
    print(f"{len(graph.states)} states, {len(graph.edges)} edges; wrote {out_path}")
    return 0


def add_plan_parsers(sub: argparse._SubParsersAction) -> None:
    """Add the ``plan`` and ``graph`` subcommands to the orchestrator's parser."""
    plan = sub.add_parser("plan", help="plan a scenario's task, write the Plan message")
    plan.add_argument("scenario", type=Path)
    plan.add_argument("--out", type=Path, required=True, help="output file (msgpack Plan)")
    plan.add_argument("--seed", type=int, default=0)
    graph = sub.add_parser("graph", help="write a scenario's constraint graph (DOT)")
    graph.add_argument("scenario", type=Path)
    graph.add_argument("--out", type=Path, required=True, help="output file (.dot)")


def run_plan_cli(args: argparse.Namespace) -> int:
    """Dispatch a parsed ``plan`` or ``graph`` command."""
    if args.command == "plan":
        return plan_command(args.scenario, args.out, args.seed)
    return graph_command(args.scenario, args.out)
