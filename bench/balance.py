"""Benchmark: projecting perturbed Talos configurations onto quasi-static balance.

Usage: python bench/balance.py [--samples N] [--leg-noise RAD]
Each sample starts at the SRDF's half_sitting with arms, torso, grippers and head drawn
uniformly in their limits, the legs perturbed by ±leg-noise and the root moved ±3 cm, and is
projected onto both-soles-fixed + CoM-at-the-support-centre (planner, issue 10). Success:
converged, sole error < 1e-6 and support margin >= 3 cm. Self-collision is counted, not
projected away (the planner's search rejects such samples).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from components.planner.constraints import ConstraintSet
from components.planner.constraints.balance import (
    quasi_static_balance_constraints,
    sole_contacts,
    support_margin,
)
from components.planner.projector import JointBounds, project
from components.planner.srdf import build_self_collision_checker, is_self_colliding
from components.robot_model import build_robot_model, reference_configuration, talos_spec

MIN_MARGIN_M = 0.03


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--samples", type=int, default=200)
    parser.add_argument("--leg-noise", type=float, default=0.1, help="rad")
    args = parser.parse_args()
    robot = build_robot_model(talos_spec())
    model = robot.model
    q0 = reference_configuration(robot, "half_sitting")
    contacts = sole_contacts(robot)
    constraints = quasi_static_balance_constraints(robot, q0, contacts)
    balance, soles = ConstraintSet(model, constraints), ConstraintSet(model, constraints[:2])
    bounds = JointBounds.from_model(model)
    checker = build_self_collision_checker(robot)

    def q_index(prefixes: tuple[str, ...]) -> np.ndarray:
        joints = range(2, model.njoints)
        return np.array(
            [model.joints[j].idx_q for j in joints if model.names[j].startswith(prefixes)]
        )

    upper, legs = q_index(("torso", "arm", "gripper", "head")), q_index(("leg",))
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    rng = np.random.default_rng(0)
    times, iterations, margins = [], [], []
    successes = colliding = 0
    for _ in range(args.samples):
        q = q0.copy()
        q[upper] = rng.uniform(lo[upper], hi[upper])
        q[legs] += rng.uniform(-args.leg_noise, args.leg_noise, len(legs))
        q[:3] += rng.uniform(-0.03, 0.03, 3)
        start = time.perf_counter()
        result = project(balance, q, np.arange(model.nv), bounds)
        times.append(time.perf_counter() - start)
        margin = support_margin(robot, result.q, contacts)
        good = result.converged and soles.error(result.q) < 1e-6 and margin >= MIN_MARGIN_M
        successes += good
        colliding += good and is_self_colliding(checker, result.q)
        iterations.append(result.iterations)
        margins.append(margin)
    ms = np.array(times) * 1e3
    print(f"balance projection, {args.samples} samples, legs ±{args.leg_noise} rad: "
          f"success {successes}/{args.samples}; time median {np.median(ms):.2f} ms, "
          f"p90 {np.percentile(ms, 90):.2f} ms, max {ms.max():.2f} ms; iterations median "
          f"{int(np.median(iterations))}, max {max(iterations)}; min margin "
          f"{min(margins) * 100:.1f} cm; self-colliding among successes {colliding}")  # fmt: skip


if __name__ == "__main__":
    main()
