"""Benchmark: the box-flip planner over seeds (success count, planning time, routes).

Usage: python bench/plan_box_flip.py [--seeds N] [--scenario FILE]
Goal (issue 10): 20/20 seeds, median planning time <= 5 s.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from components.planner.box_flip import search_box_flip
from components.planner.box_flip_problem import build_box_flip_problem
from components.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "box_flip.toml"


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--scenario", type=Path, default=SCENARIO)
    args = parser.parse_args()
    problem = build_box_flip_problem(load_scenario(args.scenario))
    times, successes = [], 0
    for seed in range(args.seeds):
        start = time.perf_counter()
        search = search_box_flip(problem, seed)
        times.append(time.perf_counter() - start)
        successes += search.result.ok
        route = next((a.route for a in search.attempts if a.ok), "none")
        print(f"seed {seed}: {'ok' if search.result.ok else 'failed'} in {times[-1]:.1f} s, "
              f"route {route}")  # fmt: skip
        for attempt in search.attempts:
            if not attempt.ok:
                print(f"    {attempt.route}: {attempt.reason}")
    print(f"box flip: {successes}/{args.seeds} planned; time median {np.median(times):.1f} s, "
          f"max {max(times):.1f} s")  # fmt: skip


if __name__ == "__main__":
    main()
