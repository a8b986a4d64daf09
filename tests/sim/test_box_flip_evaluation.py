"""The box-flip evaluation on recordings of the real simulator component (no planner yet)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bus_schemas import Header, JointCommand, encode
from components.recorder.mcap_writer import RecordingWriter
from components.runtime import InputBuffer
from components.runtime.stepping import Stepper
from components.scenario import load_scenario
from orchestrator.box_flip_evaluation import BoxFlipEvaluation, box_result
from orchestrator.evaluation import evaluate_recording, format_table
from sim.box_flip_world import BoxFlipWorld
from sim.component import SimComponent, SimConfig

pytestmark = pytest.mark.sim
BOX_FLIP = Path(__file__).resolve().parents[2] / "scenarios" / "box_flip.toml"
P = 5_000_000


def _world(sim: SimComponent) -> BoxFlipWorld:
    world = sim.world
    assert isinstance(world, BoxFlipWorld)
    return world


def record(out: Path, ticks: int, box_at_goal: bool) -> Path:
    """`ticks` of the sim component under zero commands, written as a recording."""
    sim = SimComponent(SimConfig(scenario=str(BOX_FLIP), render=False))
    path = out / "run.mcap"
    writer = RecordingWriter(path, metadata={"test": "box flip evaluation"})
    try:
        stepper, buffer = Stepper(sim), InputBuffer(sim.spec.inputs)
        state = sim.initial_state(4)
        for k in range(ticks):
            if k == 1 and box_at_goal:  # put it where the flip should leave it
                world = _world(sim)
                task = world.task
                world.set_box_pose(world.T_world_surface() @ task.goal_in_surface.matrix())
            if k > 0:
                header = Header(stamp_ns=(k - 1) * P, seq=k - 1, source="controller")
                names = tuple(_world(sim).robot.joint_names)
                zero = JointCommand(header=header, names=names, velocities_rad_s=(0.0,) * 32)
                buffer.add("controller/command", zero)
            result = stepper.run(state, buffer.take(k * P), k * P)
            state = result.state
            for topic, message in result.published:
                writer.write(topic, encode(message), k * P)
    finally:
        writer.close()
        sim.close()
    return path


def test_a_box_left_lying_fails_and_the_balance_is_measured(tmp_path: Path) -> None:
    scenario = load_scenario(BOX_FLIP)
    evaluation = evaluate_recording(record(tmp_path, 200, box_at_goal=False), scenario)
    assert isinstance(evaluation, BoxFlipEvaluation)
    assert not evaluation.success and not evaluation.box.upside_down
    assert evaluation.box.angle_error_rad == pytest.approx(np.pi, abs=0.02)  # half a turn off
    balance = evaluation.balance
    assert not balance.fell and balance.max_tilt_rad < np.radians(0.5)
    assert 0.03 < balance.min_com_margin_m < 0.15  # half_sitting: ~9.5 cm inside
    # standing still: no rocking, no sliding (a second of ticks: the sway needs half of it)
    assert balance.max_sway_m < 5e-4 and balance.max_sole_slide_m < 1e-3, balance
    assert evaluation.slip["slip_translation_m"] <= 0.02 + 1e-9
    assert "upside down False" in format_table(evaluation)
    # the summary says which criteria were missed, in words
    assert "the box is not upside down" in evaluation.failure
    assert "deg from its placement (max 3)" in evaluation.failure
    assert "the robot fell" not in evaluation.failure


def test_a_box_upside_down_at_its_goal_on_a_standing_robot_succeeds(tmp_path: Path) -> None:
    scenario = load_scenario(BOX_FLIP)
    evaluation = evaluate_recording(record(tmp_path, 100, box_at_goal=True), scenario)
    assert isinstance(evaluation, BoxFlipEvaluation)
    assert evaluation.box.upside_down, evaluation
    assert evaluation.box.position_error_m < 2e-3 and evaluation.box.angle_error_rad < 0.01
    assert evaluation.success and "SUCCEEDED" in format_table(evaluation)
    assert evaluation.failure == ""


def test_box_result_thresholds_are_the_issues() -> None:
    goal = np.diag([-1.0, 1.0, -1.0, 1.0])  # half a turn about y
    T_table = np.eye(4)
    on_goal = box_result(goal, T_table, goal)
    assert on_goal.upside_down and on_goal.position_error_m == 0.0
    shifted = goal.copy()
    shifted[0, 3] = 0.011
    assert box_result(shifted, T_table, goal).position_error_m == pytest.approx(0.011)
    assert not box_result(np.eye(4), T_table, goal).upside_down
