"""Command line of the simulator.

python -m sim snapshot SCENARIO --out scene.png [--seed N] [--posture NAME] [--base X Y YAW_DEG]
python -m sim SCENARIO --run-id ID [--connect EP] [--seed N] [--viewer] [--no-render]
    [--image-size W H] [--ground-truth-every N] [other python -m components.runtime options]

The second form runs the world as a bus component; it is an alias of
python -m components.runtime --component sim.component:SimComponent \\
    --config '{"scenario": "SCENARIO"}' --run-id ID ...
(``--run ID`` is accepted for ``--run-id ID``). The snapshot's --seed is the run seed: it
shows the faults a run with that seed samples.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from components.runtime.seeding import component_seed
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
    image = render_snapshot(scenario, component_seed(args.seed, "sim"), args.posture, base)
    write_snapshot(image, args.out)
    print(f"wrote {args.out} (left: head camera, right: overview)")
    return 0


def runtime_argv(argv: list[str]) -> list[str]:
    """The ``python -m components.runtime`` arguments of ``python -m sim SCENARIO --run-id ...``.

    Options of the sim (scenario, viewer, rendering) become the component's config; every
    other option is passed through to the runtime unchanged.
    """
    parser = argparse.ArgumentParser(prog="python -m sim SCENARIO --run-id ID")
    parser.add_argument("scenario")
    parser.add_argument("--run-id", "--run", dest="run_id", required=True)
    parser.add_argument("--viewer", action="store_true", help="SAPIEN viewer (needs a display)")
    parser.add_argument("--no-render", action="store_true", help="no camera, no sim/image")
    parser.add_argument("--image-size", type=int, nargs=2, metavar=("W", "H"))
    parser.add_argument("--ground-truth-every", type=int, default=1, metavar="N")
    args, rest = parser.parse_known_args(argv)
    config: dict[str, object] = {
        "scenario": args.scenario,
        "publish_ground_truth_every": args.ground_truth_every,
        "render": not args.no_render,
        "viewer": args.viewer,
    }
    if args.image_size:
        config["image_width_px"], config["image_height_px"] = args.image_size
    return [
        "--component",
        "sim.component:SimComponent",
        "--config",
        json.dumps(config),
        "--run-id",
        args.run_id,
        *rest,
    ]


def _run(argv: list[str]) -> int:
    from components.runtime.__main__ import main as runtime_main
    from sim.viewer import display_available

    if "--viewer" in argv and not display_available():
        print(
            "error: --viewer needs a display (DISPLAY or WAYLAND_DISPLAY is not set); "
            "run without --viewer, or use `python -m sim snapshot` for a picture",
            file=sys.stderr,
        )
        return 2
    return runtime_main(runtime_argv(argv))


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    argv = sys.argv[1:] if argv is None else argv
    try:
        if argv[:1] == ["snapshot"]:
            return _snapshot(argv[1:])
        if "--run" in argv or "--run-id" in argv:
            return _run(argv)
        print(__doc__, file=sys.stderr)
        return 2
    except (ScenarioError, SimError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
