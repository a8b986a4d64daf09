"""The box flip end to end: Talos flips the box on the table, with slip, as real processes.

Reduced for CI: 320x240 head images (a quarter of the pixels to render and search for tags)
and the plan's shorter goal, `placed` (the run ends once the hand has retreated from the
placed box, without the way back home).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bus_schemas import Plan, decode
from components.recorder.reader import McapLog
from orchestrator.launch import LaunchOptions, launch
from orchestrator.recording_info import describe

pytestmark = [pytest.mark.e2e, pytest.mark.sim]

SCENARIO = Path("scenarios/box_flip.toml")
REDUCED = ("sim.image_width_px=320", "sim.image_height_px=240", 'fsm.goal=["placed"]')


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
    assert slip["slip_translation_m"] > 0.005, slip  # the box really slipped in the hand
    assert summary["final_state"] == "done"
    info = describe(tmp_path / "run.mcap")
    assert info.complete and info.total_missing == 0
    (plan,) = [decode(m.payload) for m in McapLog(tmp_path / "run.mcap").iter_messages(
        ["planner/plan"])]  # fmt: skip
    assert isinstance(plan, Plan) and plan.parts[-1].kind == "retreat"  # no way back home
