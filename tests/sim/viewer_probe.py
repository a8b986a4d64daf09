"""Run by tests/sim/test_viewer.py on a virtual display: the same commanded ticks of the
deburring world with and without the SAPIEN viewer window; prints one JSON line."""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

from components.scenario import load_scenario
from sim.viewer import SceneViewer
from sim.world import World

TICKS = 40


def run(with_viewer: bool) -> tuple[str, int]:
    scenario = load_scenario(Path(sys.argv[1]))
    world = World(scenario, 3)
    viewer = SceneViewer(world.scene, every=4, resolution=(320, 240)) if with_viewer else None
    joints = np.zeros(len(world.robot.joint_names))
    joints[1] = 0.3  # an arm joint moves, so the redraws show motion
    digest = hashlib.sha256()
    for _ in range(TICKS):
        world.command(joints, 0.1, 0.05)
        world.step_tick()
        digest.update(world.encoder_positions().tobytes())
        odometry = world.odometry()
        digest.update(np.array([odometry.x_m, odometry.y_m, odometry.yaw_rad]).tobytes())
        if viewer is not None:
            viewer.tick()
    redraws = 0 if viewer is None else viewer.redraws
    world.close()
    return digest.hexdigest(), redraws


if __name__ == "__main__":
    shown, redraws = run(with_viewer=True)
    hidden, _ = run(with_viewer=False)
    print(json.dumps({"with_viewer": shown, "without": hidden, "redraws": redraws}))
