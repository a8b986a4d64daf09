"""Command line of the simulator.

python -m sim snapshot SCENARIO --out scene.png [--seed N] [--posture NAME] [--base X Y YAW_DEG]
python -m sim SCENARIO --run ID     (the world as a bus component: not available yet)
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from components.scenario import ScenarioError, load_scenario
from sim.base import PlanarPose
from sim.errors import SimError


def _snapshot(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="python -m sim snapshot")
    parser.add_argument("scenario", type=Path)
    parser.add_argument("--out", type=Path, default=Path("scene.png"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--posture", default="home")
    parser.add_argument("--base", type=float, nargs=3, metavar=("X_M", "Y_M", "YAW_DEG"))
    args = parser.parse_args(argv)
    from sim.snapshot import render_snapshot, write_snapshot

    scenario = load_scenario(args.scenario)
    base = PlanarPose(args.base[0], args.base[1], math.radians(args.base[2])) if args.base else None
    image = render_snapshot(scenario, args.seed, args.posture, base)
    write_snapshot(image, args.out)
    print(f"wrote {args.out} (left: head camera, right: overview)")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    argv = sys.argv[1:] if argv is None else argv
    try:
        if argv[:1] == ["snapshot"]:
            return _snapshot(argv[1:])
        if "--run" in argv:
            print(
                "python -m sim SCENARIO --run ID: the bus component is not written yet",
                file=sys.stderr,
            )
            return 2
        print(__doc__, file=sys.stderr)
        return 2
    except (ScenarioError, SimError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
