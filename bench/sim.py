"""Simulator benchmark: physics step time, rendered frame time per shader and size, start-up.

    python bench/sim.py            # prints one line per figure
Each render configuration runs in its own process (the shader is global and the first
frame includes shader compilation).
"""

from __future__ import annotations

import dataclasses
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
# This file is called sim.py: keep its folder off the path so `import sim` finds the package.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != ROOT / "bench"]
sys.path.insert(0, str(ROOT))
SCENARIO = ROOT / "scenarios" / "deburring.toml"


def _physics(runs: int = 3, steps: int = 3000) -> dict[str, float]:
    from components.scenario import load_scenario
    from sim.world import World

    scenario = load_scenario(SCENARIO)
    medians = []
    for run in range(runs):
        world = World(scenario, seed=run, render=False)
        world.command(np.full(10, 0.05), 0.3, 0.2)
        times = []
        for _ in range(steps):
            t0 = time.perf_counter()
            world.step()
            times.append(time.perf_counter() - t0)
        medians.append(statistics.median(times) * 1e3)
        world.close()
    return {"physics_step_ms_median": statistics.median(medians), "runs": runs, "steps": steps}


def _render(shader: str, width: int, height: int, frames: int = 30) -> dict[str, float]:
    from components.scenario import load_scenario
    from sim.world import World

    scenario = load_scenario(SCENARIO)
    camera = dataclasses.replace(scenario.camera, width_px=width, height_px=height)
    scenario = dataclasses.replace(scenario, camera=camera)
    t0 = time.perf_counter()
    world = World(scenario, seed=0, render=True, shader=shader)
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    world.render_true()
    first = time.perf_counter() - t0
    times = []
    for _ in range(frames):
        world.step_tick()
        t0 = time.perf_counter()
        world.render_true()
        times.append(time.perf_counter() - t0)
    world.close()
    return {
        "shader": shader,
        "size": f"{width}x{height}",
        "frame_ms_median": statistics.median(times) * 1e3,
        "first_frame_s": first,
        "build_s": build,
    }


def main() -> None:
    """Run every figure and print them as JSON lines."""
    if sys.argv[1:2] == ["--render"]:
        shader, width, height = sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
        print(json.dumps(_render(shader, width, height)))
        return
    print(json.dumps(_physics()))
    for shader in ("minimal", "default"):
        for width, height in ((320, 240), (640, 480)):
            out = subprocess.run(
                [sys.executable, __file__, "--render", shader, str(width), str(height)],
                capture_output=True,
                text=True,
                check=True,
                cwd=ROOT,
            )
            print(out.stdout.strip().splitlines()[-1])


if __name__ == "__main__":
    main()
