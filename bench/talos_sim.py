"""Talos simulator benchmark: physics step while standing, head-camera frame.

    python bench/talos_sim.py               # physics (standing, arm moving) + 640x480 frames
    python bench/talos_sim.py --steps 5000

Prints one JSON line per figure. Physics: the median wall time of one 1 ms step
(`StandingScene.step`: drive targets + `scene.step()`), standing still and with the left arm
moving, over `--steps` steps after 100 settling steps. Frames: each shader in its own process
(the shader is global and the first frame compiles it), the median of 30 frames of
`capture_rgb` on the head camera at half_sitting. The machine is shared: figures are noisy.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
# bench/sim.py would shadow the `sim` package: keep this folder off the path.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != ROOT / "bench"]
sys.path.insert(0, str(ROOT))


def _physics(steps: int) -> dict:
    from sim.humanoid import build_standing_scene, tilt_angle

    figures: dict = {"steps": steps}
    for case in ("still", "arm_moving"):
        standing = build_standing_scene()
        robot = standing.robot
        standing.step(100)
        if case == "arm_moving":
            command = np.zeros(len(robot.joint_names))
            command[robot.joint_names.index("arm_left_4_joint")] = -0.3
            robot.set_velocity_command(command)
        times = []
        for _ in range(steps):
            t0 = time.perf_counter()
            standing.step()
            times.append(time.perf_counter() - t0)
        figures[f"physics_step_ms_median_{case}"] = statistics.median(times) * 1e3
        figures[f"tilt_deg_end_{case}"] = float(np.degrees(tilt_angle(robot.root_pose())))
    return figures


def _render(shader: str, bits: int, width: int, height: int, frames: int = 30) -> dict:
    from components.scenario import CameraSettings
    from sim.camera import capture_rgb, set_camera_shader
    from sim.humanoid import build_standing_scene

    set_camera_shader(shader, bits == 8)
    settings = CameraSettings("rgbd_rgb_optical_frame", width, height, 10.0, 45.0)
    standing = build_standing_scene(camera=settings)
    camera = standing.camera
    assert camera is not None  # built with camera settings
    standing.step()
    t0 = time.perf_counter()
    capture_rgb(standing.scene, camera)
    first = time.perf_counter() - t0
    times = []
    for _ in range(frames):
        standing.step(100)
        t0 = time.perf_counter()
        capture_rgb(standing.scene, camera)
        times.append(time.perf_counter() - t0)
    return {
        "shader": shader,
        "picture_bits": bits,
        "size": f"{width}x{height}",
        "frame_ms_median": statistics.median(times) * 1e3,
        "first_frame_s": first,
    }


RENDER_CONFIGS = (("minimal", 8, 640, 480), ("default", 32, 640, 480))


def main() -> None:
    """Print the physics figures, then one line per render configuration."""
    if sys.argv[1:2] == ["--render"]:
        shader, bits, width, height = sys.argv[2], *(int(a) for a in sys.argv[3:6])
        print(json.dumps(_render(shader, bits, width, height)))
        return
    steps = int(sys.argv[sys.argv.index("--steps") + 1]) if "--steps" in sys.argv else 2000
    print(json.dumps(_physics(steps)))
    for config in RENDER_CONFIGS:
        out = subprocess.run(
            [sys.executable, __file__, "--render", *(str(c) for c in config)],
            capture_output=True,
            text=True,
            check=True,
            cwd=ROOT,
        )
        print(out.stdout.strip().splitlines()[-1])


if __name__ == "__main__":
    main()
