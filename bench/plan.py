"""Benchmark: the default deburring scenario over 20 seeds (success, planning time, path).

Usage: python bench/plan.py [SCENARIO] [--seeds N]
Planning time excludes building the problem (model, collision pairs), done once (the planner
component caches it per scenario text). Goal: 20/20 and a median <= 0.7 s; the anchor, HPP,
takes 0.8-1.3 s on this task. Wall-clock figures are noisy on a shared machine: read medians.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from components.planner import PlannedPath, PlanningProblem, build_problem, plan_task
from components.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def tool_path_length(problem: PlanningProblem, plan: PlannedPath, step_s: float = 0.02) -> float:
    """Length of the tool-tip path, in metres, sampled every `step_s`."""
    import pinocchio as pin

    data = problem.model.createData()
    points = []
    for t in np.arange(0.0, plan.trajectory.duration_s + step_s, step_s):
        q, _ = plan.trajectory.evaluate(problem.model, float(t))
        pin.framesForwardKinematics(problem.model, data, q)
        points.append(data.oMf[problem.gripper_frame_id].translation.copy())
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios" / "deburring.toml"))
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    t0 = time.perf_counter()
    problem = build_problem(load_scenario(args.scenario))
    print(f"problem built in {time.perf_counter() - t0:.3f} s")
    times, lengths, ok = [], [], 0
    for seed in range(args.seeds):
        t = time.perf_counter()
        result = plan_task(problem, seed)
        times.append(time.perf_counter() - t)
        if isinstance(result, PlannedPath):
            ok += 1
            lengths.append(tool_path_length(problem, result))
            print(
                f"seed {seed:2d}: ok   {times[-1]:.3f} s  "
                f"{result.trajectory.duration_s:6.1f} s traj  "
                f"{lengths[-1]:.2f} m tool path  {result.stats.collision_checks} checks"
            )
        else:
            print(f"seed {seed:2d}: FAIL {times[-1]:.3f} s  {result.subject}: {result.reason}")
    print(
        f"success {ok}/{args.seeds}; planning time median {statistics.median(times):.3f} s, "
        f"min {min(times):.3f} s, max {max(times):.3f} s"
    )
    if lengths:
        print(
            f"tool-tip path length median {statistics.median(lengths):.2f} m "
            f"(min {min(lengths):.2f}, max {max(lengths):.2f})"
        )
    goal = ok == args.seeds and statistics.median(times) <= 0.7
    print(f"goal (all seeds, median <= 0.7 s): {'met' if goal else 'NOT met'}")


if __name__ == "__main__":
    main()
