"""``python -m orchestrator``: the system's command line.

Commands:
    demo                  the smallest real run (recorder + two components), then `info`
    info RUN.mcap         what a recording holds: channels, schemas, counts, time span, gaps
    view RUN.mcap         show a recording in Rerun (--save RUN.rrd, --no-images, --image-every N)
    replay RUN.mcap --swap C [--out NEW.mcap] [--set k=v] [--atol X] [--live] [--until S]
                          re-run one component against a recording, report the first divergence
    plan SCENARIO --out PLAN.msgpack [--seed N]
                          plan the scenario's task, print its parts, write the Plan message
    graph SCENARIO --out GRAPH.dot
                          write the scenario's constraint graph (Graphviz DOT)
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from components.recorder.reader import RecordingError


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m orchestrator", description=(__doc__ or "").split("\n")[0]
    )
    sub = p.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="run the smallest real system and describe its recording")
    demo.add_argument("--out", type=Path, default=None)
    demo.add_argument("--seconds", type=float, default=2.0)
    demo.add_argument("--seed", type=int, default=0)
    launch = sub.add_parser("launch", help="run the whole system on a scenario")
    launch.add_argument("scenario", type=Path)
    launch.add_argument("--seed", type=int, default=0)
    launch.add_argument("--open-loop", action="store_true", help="no vision task (comparison)")
    launch.add_argument("--out", type=Path, default=None, help="output folder (default: new)")
    launch.add_argument("--set", dest="sets", action="append", default=[],
                        metavar="PROC.KEY=VALUE", help="override a process's config")  # fmt: skip
    launch.add_argument("--graph", type=Path, default=None, help="launch graph (default: ours)")
    launch.add_argument("--timeout", type=float, default=3600.0, help="wall-clock bound (s)")
    launch.add_argument(
        "--rerun", action="store_true", help="stream to Rerun live (a viewer, or DIR/live.rrd)"
    )
    info = sub.add_parser("info", help="describe a recording")
    info.add_argument("recording", type=Path)
    from orchestrator.view_cli import add_view_parser

    add_view_parser(sub)
    from orchestrator.replay_cli import add_replay_parser

    add_replay_parser(sub)
    from orchestrator.plan_cli import add_plan_parsers

    add_plan_parsers(sub)
    return p


def _launch(args: argparse.Namespace, argv: list[str] | None) -> int:
    from components.scenario import ScenarioError
    from orchestrator.graph import DEFAULT_GRAPH, GraphError
    from orchestrator.launch import LaunchOptions, launch
    from orchestrator.launcher import LaunchError

    opts = LaunchOptions(
        scenario=args.scenario, seed=args.seed, open_loop=args.open_loop, out=args.out,
        sets=args.sets, graph=args.graph or DEFAULT_GRAPH, wall_timeout_s=args.timeout,
        rerun=args.rerun,
        command_line=" ".join(["python -m orchestrator", *(argv or sys.argv[1:])]),
    )  # fmt: skip
    try:
        return launch(opts)
    except (ScenarioError, GraphError, LaunchError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    logging.basicConfig(level="WARNING", format="%(levelname)s %(message)s")
    if args.command == "demo":
        from orchestrator.demo import run_demo

        run_demo(args.out, args.seconds, args.seed)
        return 0
    if args.command == "launch":
        return _launch(args, argv)
    if args.command == "replay":
        from orchestrator.replay_cli import replay_command

        return replay_command(
            args.recording, args.swap, args.out, args.sets, args.atol, args.live, args.until_s
        )
    if args.command == "info":
        from orchestrator.recording_info import describe, format_info

        try:
            print(format_info(describe(args.recording)))
        except RecordingError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        return 0
    if args.command in ("plan", "graph"):
        from orchestrator.plan_cli import run_plan_cli

        return run_plan_cli(args)
    if args.command == "view":
        from orchestrator.view_cli import run_view

        return run_view(args)
    return 2


if __name__ == "__main__":
    sys.exit(main())
