"""The box flip end to end: Talos flips the box on the table, with slip, as real processes;
and the regrasp scenario, where one hand hands the box over to the other through the table.

Reduced for CI: 320x240 head images (a quarter of the pixels to render and search for tags)
and the plan's shorter goal, `placed` (the run ends once the hand has retreated from the
placed box, without the way back home).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bus_schemas import GripperCommand, Plan, decode
from components.recorder.reader import McapLog
from orchestrator.launch import LaunchOptions, launch
from orchestrator.recording_info import describe

pytestmark = [pytest.mark.e2e, pytest.mark.sim]

SCENARIO = Path("scenarios/box_flip.toml")
REDUCED = ("sim.image_width_px=320", "sim.image_height_px=240", 'fsm.goal=["placed"]')


def _assert_stood_steadily(balance: dict) -> None:
    """No rocking and no sliding feet: with the CoM fed back at 2/s the half turn rocked the
    robot (CoM sway 6-13 mm at 2 Hz) and slid a sole 8-10 mm, until a sole left the floor."""
    assert balance["max_sway_m"] < 0.004 and balance["max_sole_slide_m"] < 0.003, balance


def test_reduced_box_flip_succeeds_with_slip_and_balance(tmp_path: Path) -> None:
    options = LaunchOptions(scenario=SCENARIO, seed=0, out=tmp_path, sets=REDUCED,
                            wall_timeout_s=400)  # fmt: skip
    code = launch(options)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert code == 0 and summary["success"], summary
    box, balance, slip = summary["box"], summary["balance"], summary["slip"]
    assert box["upside_down"] and box["position_error_m"] <= 0.01, box
    assert box["angle_error_rad"] <= 0.0524, box  # 3 degrees
    assert not balance["fell"] and balance["min_com_margin_m"] >= 0.03, balance
    _assert_stood_steadily(balance)
    assert slip["slip_translation_m"] > 0.005, slip  # the box really slipped in the hand
    assert summary["final_state"] == "done"
    info = describe(tmp_path / "run.mcap")
    assert info.complete and info.total_missing == 0
    (plan,) = [decode(m.payload) for m in McapLog(tmp_path / "run.mcap").iter_messages(
        ["planner/plan"])]  # fmt: skip
    assert isinstance(plan, Plan) and plan.parts[-1].kind == "retreat"  # no way back home


def test_reduced_regrasp_hands_the_box_over_and_succeeds(tmp_path: Path) -> None:
    """box_flip_regrasp.toml: no one-hand route exists, the plan hands the box over on the
    table, and the run closes both grippers on the box in turn (each grasp with its slip)."""
    options = LaunchOptions(scenario=Path("scenarios/box_flip_regrasp.toml"), seed=0,
                            out=tmp_path, sets=REDUCED, wall_timeout_s=600)  # fmt: skip
    code = launch(options)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert code == 0 and summary["success"] and summary["final_state"] == "done", summary
    box, balance = summary["box"], summary["balance"]
    assert box["upside_down"] and box["position_error_m"] <= 0.01, box
    assert box["angle_error_rad"] <= 0.0524, box
    assert not balance["fell"] and balance["min_com_margin_m"] >= 0.03, balance
    _assert_stood_steadily(balance)
    log = McapLog(tmp_path / "run.mcap")
    (plan,) = [decode(m.payload) for m in log.iter_messages(["planner/plan"])]
    assert isinstance(plan, Plan)
    lifts = [(p.gripper, p.handle) for p in plan.parts if p.kind == "lift"]
    assert len(lifts) == 2 and lifts[0][0] != lifts[1][0], lifts
    closed = []  # the grippers in the order they closed on the box
    for m in log.iter_messages(["controller/gripper"]):
        command = decode(m.payload)
        assert isinstance(command, GripperCommand)
        if command.close and (not closed or closed[-1] != command.gripper):
            closed.append(command.gripper)
    assert closed == [g for g, _ in lifts], closed
