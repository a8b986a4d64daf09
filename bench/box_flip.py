"""The box flip over N seeds, closed loop (visual servoing) and --open-loop side by side.

Usage: python bench/box_flip.py [--seeds N] [--first-seed K] [--mode both|closed|open]
Each run is `python -m orchestrator launch scenarios/box_flip.toml --seed K` in-process; a line
per run as it ends (success, the box's final error, balance margin, fall, sway, sole slide,
slip), then per mode the success count and medians. Runs are deterministic (lockstep): only
the real-time factor depends on the machine's load.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
from pathlib import Path

from orchestrator.launch import LaunchOptions, launch


def run_many(scenario: Path, seeds: range, open_loop: bool) -> list[dict]:
    results = []
    for seed in seeds:
        with tempfile.TemporaryDirectory() as tmp:
            launch(LaunchOptions(scenario=scenario, seed=seed, open_loop=open_loop,
                                 out=Path(tmp), wall_timeout_s=1800))  # fmt: skip
            summary = json.loads((Path(tmp) / "summary.json").read_text())
        results.append(summary)
        box, balance, slip = summary["box"], summary["balance"], summary["slip"]
        mode = "open" if open_loop else "closed"
        print(f"seed {seed} {mode}: {'ok' if summary['success'] else 'FAIL'} "
              f"box {box['position_error_m'] * 1e3:.1f} mm / {box['angle_error_rad']:.3f} rad "
              f"upside down {box['upside_down']}; margin {balance['min_com_margin_m'] * 1e3:.0f} "
              f"mm, fell {balance['fell']}, sway {balance['max_sway_m'] * 1e3:.1f} mm, sole "
              f"slide {balance['max_sole_slide_m'] * 1e3:.1f} mm; "
              f"slip {slip.get('slip_translation_m', 0) * 1e3:.1f} "
              f"mm; rtf {summary['real_time_factor']:.2f}"
              + ("" if summary["final_state"] == "done" else f"; {summary['final_state']}: "
                 f"{summary['failure']}"), flush=True)  # fmt: skip
    return results


def describe(label: str, results: list[dict]) -> str:
    ok = sum(r["success"] for r in results)
    errors = [r["box"]["position_error_m"] * 1e3 for r in results if r["box"]["upside_down"]]
    median = statistics.median(errors) if errors else float("nan")
    rtf = statistics.median(r["real_time_factor"] for r in results)
    sway = statistics.median(r["balance"]["max_sway_m"] * 1e3 for r in results)
    slide = statistics.median(r["balance"]["max_sole_slide_m"] * 1e3 for r in results)
    return (f"{label:12} {ok}/{len(results)} succeeded; box error median {median:.1f} mm "
            f"(upside down runs); medians of the runs' max sway {sway:.1f} mm and max sole "
            f"slide {slide:.1f} mm; real-time factor median {rtf:.2f}")  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    p.add_argument("--scenario", type=Path, default=Path("scenarios/box_flip.toml"))
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--mode", choices=("both", "closed", "open"), default="both")
    args = p.parse_args()
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    if args.mode in ("both", "closed"):
        print(describe("closed loop", run_many(args.scenario, seeds, False)), flush=True)
    if args.mode in ("both", "open"):
        print(describe("open loop", run_many(args.scenario, seeds, True)), flush=True)


if __name__ == "__main__":
    main()
