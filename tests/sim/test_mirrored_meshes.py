"""Talos's mirrored right-arm collision meshes: loaded as mirrored copies, they do not crash
PhysX when they touch the table (loaded with the URDF's negative scale, they did)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from components.robot_model import build_robot_model, talos_spec
from sim.mirrored_meshes import mirror_binary_stl, read_binary_stl, unmirrored_collisions

pytestmark = pytest.mark.sim
ROOT = Path(__file__).resolve().parents[2]

# A configuration recorded when the right forearm rests on the table (regrasp scenario, seed
# 1, 19.145 s): the step after it segfaulted with the negatively scaled meshes.
RESTING_JOINTS = (
    0.0017, -0.0336, -1.3394, 1.0979, -0.173, -0.0348, 0.0036, -0.0306, -1.368, 1.1562,
    -0.2028, -0.0349, 0.1392, 0.6695, -0.0946, 1.3095, 0.0233, -0.8812, 0.0011, 0.0037,
    0.0526, 0.0, 0.4763, -1.8964, -0.5939, -1.3525, 2.307, -0.936, 0.6004, -0.0, -0.0833,
    -0.2024,
)  # fmt: skip
RESTING_ROOT = ((-0.1297, -0.0352, 0.8901), (0.03234, 0.20623, -0.00205, 0.97797))


def _triangles(path: Path) -> np.ndarray:
    return read_binary_stl(path)[1]["vertices"].astype(np.float64)


def _signed_volume(triangles: np.ndarray) -> float:
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def test_a_mirrored_copy_is_the_reflected_mesh_still_facing_outwards(tmp_path: Path) -> None:
    text = build_robot_model(talos_spec()).urdf_text
    out = unmirrored_collisions(text, tmp_path)
    assert 'scale="1 -1 1"' in text and "mirrored_" in out
    copies = sorted(tmp_path.glob("mirrored_*.stl"))
    assert copies  # the right arm's meshes
    source = Path(next(line for line in text.split('"') if line.endswith("arm_5_collision.STL")))
    target = tmp_path / "arm_5.stl"
    mirror_binary_stl(source, target, (1.0, -1.0, 1.0))
    before, after = _triangles(source), _triangles(target)
    # the same points reflected in y, each face's vertices in the reverse order
    np.testing.assert_allclose(after[:, ::-1] * [1.0, -1.0, 1.0], before, atol=1e-7)
    assert _signed_volume(before) > 0.0
    assert _signed_volume(after) == pytest.approx(_signed_volume(before), rel=1e-6)


def test_the_right_forearm_resting_on_the_table_steps_without_crashing() -> None:
    """In a process of its own: a segfault there fails the test instead of killing pytest."""
    script = textwrap.dedent(f"""
        import numpy as np, pinocchio as pin
        from components.robot_model import build_robot_model, talos_spec
        from components.scenario import load_scenario
        from sim.box_flip_world import BoxFlipWorld
        scenario = load_scenario("scenarios/box_flip_regrasp.toml")
        world = BoxFlipWorld(scenario, 1, robot_model=build_robot_model(talos_spec()),
                             render=False)
        (x, y, z), (qx, qy, qz, qw) = {RESTING_ROOT!r}
        T = np.eye(4)
        T[:3, :3] = pin.Quaternion(qw, qx, qy, qz).toRotationMatrix()
        T[:3, 3] = (x, y, z)
        world.robot.reset(np.array({RESTING_JOINTS!r}), T)
        world.command(np.zeros({len(RESTING_JOINTS)}))
        world.step(1)
        contacts = [c for c in world.scene.get_contacts()
                    if {{b.entity.name for b in c.bodies}} == {{"arm_right_5_link", "table"}}]
        world.step(200)
        print("touching", bool(contacts))
    """)
    run = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True,
                         text=True, timeout=300)  # fmt: skip
    assert run.returncode == 0, f"exit {run.returncode}: {run.stderr[-2000:]}"
    assert "touching True" in run.stdout  # the forearm did rest on the table
