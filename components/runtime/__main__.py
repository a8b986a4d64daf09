"""``python -m components.runtime``: the one entry point of every component process.

Example:
    python -m components.runtime --component components.demo:Pinger --run-id r1 \\
        --connect tcp/127.0.0.1:7447 --config '{"max_value": 10}'
"""

from __future__ import annotations

import argparse
import json
import logging
import sys

from components.runtime.bus import BusConfig
from components.runtime.contract import ComponentError
from components.runtime.live import LiveRunner, RunSettings
from components.runtime.loader import build_component


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="python -m components.runtime", description=(__doc__ or "").split("\n")[0]
    )
    p.add_argument("--component", required=True, help="package.module:ClassName")
    p.add_argument("--config", default="{}", help="component config as JSON")
    p.add_argument("--run-id", required=True)
    p.add_argument("--prefix", default="mm")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--mode", choices=("peer", "client", "router"), default="peer")
    p.add_argument("--listen", action="append", default=[], help="endpoint to listen on")
    p.add_argument("--connect", action="append", default=[], help="endpoint to connect to")
    p.add_argument("--wait-for", default="", help="comma-separated components to wait for")
    p.add_argument("--until-ns", type=int, default=None, help="stop after this tick")
    p.add_argument("--log-level", default="INFO")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        component = build_component(args.component, json.loads(args.config))
    except (ComponentError, json.JSONDecodeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    name = component.spec.name
    logging.basicConfig(
        level=args.log_level,
        format=f"%(asctime)s {name} %(levelname)s %(message)s",
        stream=sys.stderr,
    )
    settings = RunSettings(
        bus=BusConfig(
            run_id=args.run_id,
            prefix=args.prefix,
            mode=args.mode,
            listen=tuple(args.listen),
            connect=tuple(args.connect),
        ),
        seed=args.seed,
        wait_for=tuple(w for w in args.wait_for.split(",") if w),
        until_ns=args.until_ns,
    )
    return LiveRunner(component, settings).run()


if __name__ == "__main__":
    sys.exit(main())
