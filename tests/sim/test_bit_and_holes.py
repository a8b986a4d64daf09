"""The holes are real geometry: an aligned bit enters, a misaligned one is stopped with contact."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
from conftest import PRE_DRILL_BASE, tip_ik, tip_velocity_command

from components.scenario import Scenario
from sim.world import World

pytestmark = pytest.mark.sim
HOLE = "h4"
SPEED_M_S = 0.02


@pytest.fixture(scope="module")
def world(nominal: Scenario) -> Iterator[World]:
    w = World(nominal, seed=0, render=False)
    yield w
    w.close()


def _insert(world: World, lateral_m: float, seconds: float) -> tuple[float, float]:
    """Start 10 mm before the hole entry, push along the axis; (final depth, max force)."""
    s = world.scenario
    T_hole = s.part.T_world_hole(HOLE)
    start = T_hole.copy()
    start[:3, 3] += -0.010 * T_hole[:3, 2] + lateral_m * T_hole[:3, 0]
    world.reset_robot(s.robot.posture("pre_drill"), PRE_DRILL_BASE)
    world.reset_robot(tip_ik(world, start, s.robot.posture("pre_drill")), PRE_DRILL_BASE)
    max_force = 0.0
    for _ in range(round(seconds * s.timing.control_hz)):
        err = start[:3, 3] + lateral_m * 0 - world.T_world_tip()[:3, 3]
        lateral = err - np.dot(err, T_hole[:3, 2]) * T_hole[:3, 2]
        twist = np.concatenate([SPEED_M_S * T_hole[:3, 2] + 5.0 * lateral, np.zeros(3)])
        world.command(tip_velocity_command(world, twist), 0.0, 0.0)
        world.step_tick()
        max_force = max([max_force, *(c.force_n for c in world.tool_contacts())])
    T_hole_tip = np.linalg.inv(T_hole) @ world.T_world_tip()
    return float(T_hole_tip[2, 3]), max_force


def test_aligned_bit_passes_into_the_hole(world: World) -> None:
    depth, max_force = _insert(world, 0.0, 1.5)
    assert depth >= 0.015
    assert max_force < 1.0


def test_bit_off_the_hole_is_stopped_and_contact_reported(world: World) -> None:
    depth, max_force = _insert(world, 0.004, 1.0)  # 4 mm off axis: beyond the 2 mm clearance
    assert depth < 0.001
    assert max_force > 5.0
    contacts = world.tool_contacts()
    assert contacts and contacts[0].body == world.scenario.part.name
    # The plate pushes the bit back, against the insertion direction.
    axis = world.scenario.part.T_world_hole(HOLE)[:3, 2]
    assert np.dot(contacts[0].force_world_n, axis) < 0
