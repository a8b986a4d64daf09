"""The paper's claim, measured: closed loop (visual servoing) vs --open-loop, N seeds each.

Runs `python -m orchestrator launch scenarios/deburring.toml` in-process for every seed in both
modes (or one: `--mode closed|open`) and prints a line per run as it ends, then success rates,
mean and worst lateral error and the real-time factor per mode. Runs are deterministic (lockstep),
so success and errors do not depend on the machine's load; the real-time factor does.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
from pathlib import Path

from orchestrator.launch import LaunchOptions, launch


def run_many(scenario: Path, seeds: range, open_loop: bool, sets: list[str]) -> list[dict]:
    results = []
    for seed in seeds:
        with tempfile.TemporaryDirectory() as tmp:
            launch(LaunchOptions(scenario=scenario, seed=seed, open_loop=open_loop,
                                 out=Path(tmp), sets=sets, wall_timeout_s=1800))  # fmt: skip
            summary = json.loads((Path(tmp) / "summary.json").read_text())
        results.append(summary)
        holes = " ".join(
            f"{h['name']}:{'ok' if h['success'] else 'FAIL'}/{h['lateral_error_m'] * 1e3:.2f}mm"
            for h in summary["holes"]
        )
        mode = "open" if open_loop else "closed"
        print(f"seed {seed} {mode}: {holes} rtf {summary['real_time_factor']:.2f}", flush=True)
    return results


def describe(label: str, results: list[dict]) -> str:
    holes = [h for r in results for h in r["holes"]]
    ok = sum(h["success"] for h in holes)
    lateral = [h["lateral_error_m"] for h in holes if h["visited"]]
    rtf = statistics.median(r["real_time_factor"] for r in results)
    runs = sum(r["success"] for r in results)
    mean = statistics.fmean(lateral) * 1e3 if lateral else float("nan")
    worst = max(lateral) * 1e3 if lateral else float("nan")
    return (f"{label:12} holes {ok}/{len(holes)} ({100 * ok / max(1, len(holes)):.0f}%), "
            f"runs {runs}/{len(results)}, lateral error mean {mean:.2f} mm worst {worst:.2f} mm, "
            f"real-time factor median {rtf:.2f}")  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    p.add_argument("--scenario", type=Path, default=Path("scenarios/deburring.toml"))
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--mode", choices=("both", "closed", "open"), default="both")
    p.add_argument("--set", dest="sets", action="append", default=[])
    args = p.parse_args()
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    if args.mode in ("both", "closed"):
        closed = run_many(args.scenario, seeds, False, args.sets)
        print(describe("closed loop", closed), flush=True)
    if args.mode in ("both", "open"):
        opened = run_many(args.scenario, seeds, True, args.sets)
        print(describe("open loop", opened), flush=True)


if __name__ == "__main__":
    main()
