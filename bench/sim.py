"""Simulator benchmark: physics step, component tick, rendered frame per shader/format/size.

    python bench/sim.py            # prints one JSON line per figure
    python bench/sim.py --repeats 3

Each render configuration runs in its own process (the shader and picture formats are
global, and the first frame includes shader compilation); configurations are interleaved
and repeated, and the median over repeats of the per-process medians is printed. The
machine is shared: figures are noisy. A frame is `sim.camera.capture_rgb`: ``update_render``
+ frustum culling + ``take_picture`` + ``get_picture`` + conversion to (h, w, 3) uint8, i.e.
`World.render_true`; ``split_ms`` times those steps one by one over further frames.
``sapien_minimal`` without culling is the path before our shader pack (`sim/camera.py`).
``tags`` counts the AprilTags OpenCV finds in the frame at the pre-drilling pose (4 expected:
drill + 3).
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


def _tags_found(image: np.ndarray) -> int:
    import cv2

    from sim.tags import tag_dictionary

    detector = cv2.aruco.ArucoDetector(tag_dictionary(), cv2.aruco.DetectorParameters())
    _, ids, _ = detector.detectMarkers(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY))
    return 0 if ids is None else len(ids)


def _split(world, frames: int, cull: bool) -> dict[str, float]:
    """Median ms of each step of `capture_rgb`, timed one by one."""
    from contextlib import nullcontext

    from sim.camera import culled_to_view, rgba_to_rgb

    scene, camera = world.scene, world.camera
    steps: dict[str, list[float]] = {
        k: [] for k in ("update_render", "cull", "take_picture", "get_picture", "to_rgb")
    }
    for _ in range(frames):
        world.step_tick()
        t0 = time.perf_counter()
        scene.update_render()
        t1 = time.perf_counter()
        with culled_to_view(scene, camera) if cull else nullcontext():
            t2 = time.perf_counter()
            camera.take_picture()
        t3 = time.perf_counter()
        rgba = camera.get_picture("Color")
        t4 = time.perf_counter()
        rgba_to_rgb(rgba)
        t5 = time.perf_counter()
        for key, dt in zip(steps, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4), strict=True):
            steps[key].append(dt * 1e3)
    return {k: round(statistics.median(v), 2) for k, v in steps.items()}


def _render(shader: str, bits: int, width: int, height: int, cull: bool, frames: int = 30) -> dict:
    from components.scenario import Faults, load_scenario
    from sim.base import PlanarPose
    from sim.camera import capture_rgb
    from sim.world import World

    scenario = load_scenario(SCENARIO)
    camera = dataclasses.replace(scenario.camera, width_px=width, height_px=height)
    scenario = dataclasses.replace(scenario, camera=camera, faults=Faults())
    t0 = time.perf_counter()
    world = World(scenario, seed=0, render=True, shader=shader, eight_bit=bits == 8)
    build = time.perf_counter() - t0
    world.reset_robot(scenario.robot.posture("pre_drill"), PlanarPose(1.221, 0.233, 0.0))
    world.step()
    assert world.camera is not None
    t0 = time.perf_counter()
    image = capture_rgb(world.scene, world.camera, cull)
    first = time.perf_counter() - t0
    times = []
    for _ in range(frames):
        world.step_tick()
        t0 = time.perf_counter()
        capture_rgb(world.scene, world.camera, cull)
        times.append(time.perf_counter() - t0)
    split = _split(world, frames, cull)
    world.close()
    return {
        "shader": shader,
        "picture_bits": bits,
        "size": f"{width}x{height}",
        "cull": cull,
        "frame_ms_median": statistics.median(times) * 1e3,
        "split_ms": split,
        "tags": _tags_found(image),
        "first_frame_s": first,
        "build_s": build,
    }


def _ticks(ticks: int = 400) -> dict[str, float]:
    """Component step (5 physics steps, contacts, messages) + encoding, no rendering."""
    from bus_schemas import encode
    from sim.component import SimComponent, SimConfig

    sim = SimComponent(SimConfig(scenario=str(SCENARIO), render=False))
    state = sim.initial_state(0)
    times = []
    for k in range(ticks):
        t0 = time.perf_counter()
        state, outputs = sim.step(state, [], k * sim.period_ns)
        for message in outputs:
            encode(message)
        times.append(time.perf_counter() - t0)
    sim.close()
    return {"sim_tick_no_render_ms_median": statistics.median(times[1:]) * 1e3, "ticks": ticks}


RENDER_CONFIGS = (  # (shader, picture bits, width, height, cull)
    ("sapien_minimal", 8, 640, 480, False),
    ("minimal", 8, 640, 480, True),
    ("minimal", 32, 640, 480, True),
    ("sapien_minimal", 8, 320, 240, False),
    ("minimal", 8, 320, 240, True),
    ("default", 32, 640, 480, True),
)


def _render_process(config: tuple[str, int, int, int, bool]) -> dict:
    out = subprocess.run(
        [sys.executable, __file__, "--render", *(str(c) for c in config)],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    """Run every figure and print them as JSON lines."""
    if sys.argv[1:2] == ["--render"]:
        shader = sys.argv[2]
        bits, width, height = (int(a) for a in sys.argv[3:6])
        print(json.dumps(_render(shader, bits, width, height, sys.argv[6] == "True")))
        return
    repeats = int(sys.argv[sys.argv.index("--repeats") + 1]) if "--repeats" in sys.argv else 3
    print(json.dumps(_physics()))
    print(json.dumps(_ticks()))
    results: dict[tuple[str, int, int, int, bool], list[dict]] = {c: [] for c in RENDER_CONFIGS}
    for _ in range(repeats):
        for config in RENDER_CONFIGS:
            results[config].append(_render_process(config))
    for runs in results.values():
        line = dict(runs[-1])
        line["frame_ms_median"] = statistics.median(r["frame_ms_median"] for r in runs)
        line["frame_ms_per_repeat"] = [round(r["frame_ms_median"], 1) for r in runs]
        line["split_ms"] = {
            k: statistics.median(r["split_ms"][k] for r in runs) for k in line["split_ms"]
        }
        line["repeats"] = len(runs)
        print(json.dumps(line))


if __name__ == "__main__":
    main()
