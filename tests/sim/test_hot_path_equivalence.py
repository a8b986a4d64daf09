"""The simulator's per-step code in plain Python gives the same bits as its numpy formulation.

The drive integration and the tool's contacts run every physics step; they were rewritten for
speed with Python floats. Replay and run-to-run determinism compare payload bytes, so these
tests compare with the numpy formulation bit for bit (``tobytes`` / ``repr``), not to a
tolerance.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from conftest import PRE_DRILL_BASE, tip_ik, tip_velocity_command

from components.scenario import Scenario
from sim.drive_targets import integrate_targets
from sim.ground_truth import ToolContact, ToolContactReader, tool_contacts
from sim.world import World

HOLE = "h4"


def _integrate_numpy(target, velocity, lower, upper, dt_s):  # type: ignore[no-untyped-def]
    moved = target + velocity * dt_s
    clipped = np.clip(moved, lower, upper)
    return clipped, np.where(clipped != moved, 0.0, velocity)


def test_integrate_targets_matches_numpy_bit_for_bit() -> None:
    rng = np.random.default_rng(7)
    n = 12
    lower, upper = rng.uniform(-3.0, 0.0, n), rng.uniform(0.0, 3.0, n)
    lower[0], upper[1] = 0.0, 0.0  # limits at zero, where signed zeros could differ
    for _ in range(500):
        target = rng.uniform(-3.5, 3.5, n)
        target[2], target[3] = lower[2], upper[3]  # exactly on a limit
        velocity = rng.normal(0.0, 50.0, n)
        velocity[4] = 0.0
        velocity[5] = -0.0
        want_q, want_v = _integrate_numpy(target, velocity, lower, upper, 1e-3)
        got_q, got_v = integrate_targets(
            target.tolist(), velocity.tolist(), lower.tolist(), upper.tolist(), 1e-3
        )
        assert np.array(got_q).tobytes() == want_q.tobytes()
        assert np.array(got_v).tobytes() == want_v.tobytes()


def _contacts_numpy(scene, tool_name: str, dt_s: float) -> tuple[ToolContact, ...]:  # type: ignore[no-untyped-def]
    """The former formulation (numpy per point), kept here as the oracle."""
    impulses: dict[str, list[np.ndarray]] = {}
    sums: dict[str, tuple[list[tuple[float, float, float]], float]] = {}
    for contact in scene.get_contacts():
        b0, b1 = contact.bodies
        if b0.entity.name == tool_name:
            sign, other = 1.0, b1
        elif b1.entity.name == tool_name:
            sign, other = -1.0, b0
        else:
            continue
        points, sep = sums.get(other.entity.name, ([], np.inf))
        parts = impulses.setdefault(other.entity.name, [])
        for point in contact.points:
            parts.append(sign * np.asarray(point.impulse, dtype=np.float64) / dt_s)
            p = point.position
            points.append((float(p[0]), float(p[1]), float(p[2])))
            sep = min(sep, float(point.separation))
        sums[other.entity.name] = (points, sep)
    out = []
    for name, (points, sep) in sorted(sums.items()):
        f = np.array([math.fsum(v[i] for v in impulses[name]) for i in range(3)])
        force = (float(f[0]), float(f[1]), float(f[2]))
        out.append(ToolContact(name, float(np.linalg.norm(f)), force, tuple(sorted(points)), sep))
    return tuple(out)


@pytest.fixture(scope="module")
def world(nominal: Scenario) -> Iterator[World]:
    w = World(nominal, seed=0, render=False)
    yield w
    w.close()


@pytest.mark.sim
def test_contact_reader_matches_the_numpy_formulation(world: World) -> None:
    """Push the bit 4 mm off the hole axis into the plate: many contact points, every step."""
    s = world.scenario
    T_hole = s.part.T_world_hole(HOLE)
    start = T_hole.copy()
    start[:3, 3] += -0.010 * T_hole[:3, 2] + 0.004 * T_hole[:3, 0]
    world.reset_robot(s.robot.posture("pre_drill"), PRE_DRILL_BASE)
    world.reset_robot(tip_ik(world, start, s.robot.posture("pre_drill")), PRE_DRILL_BASE)
    reader = ToolContactReader(world.scene, s.tool.name, world.dt_s)
    touching = 0
    for _ in range(150):
        twist = np.concatenate([0.02 * T_hole[:3, 2], np.zeros(3)])
        world.command(tip_velocity_command(world, twist), 0.0, 0.0)
        world.step()
        want = _contacts_numpy(world.scene, s.tool.name, world.dt_s)
        assert repr(reader.read()) == repr(want)
        assert repr(tool_contacts(world.scene, s.tool.name, world.dt_s)) == repr(want)
        touching += bool(want and want[0].points_world_m)
    assert touching > 50, "the bit should press on the plate for most of the steps"
