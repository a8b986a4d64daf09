"""The box flip end to end: Talos flips the box on the table, with slip, as real processes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from orchestrator.launch import LaunchOptions, launch

pytestmark = [pytest.mark.e2e, pytest.mark.sim]

SCENARIO = Path("scenarios/box_flip.toml")


def test_box_flip_succeeds_with_slip_and_balance(tmp_path: Path) -> None:
    code = launch(LaunchOptions(scenario=SCENARIO, seed=0, out=tmp_path, wall_timeout_s=400))
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert code == 0 and summary["success"], summary
    box, balance, slip = summary["box"], summary["balance"], summary["slip"]
    assert box["upside_down"] and box["position_error_m"] <= 0.01, box
    assert box["angle_error_rad"] <= 0.0524, box  # 3 degrees
    assert not balance["fell"] and balance["min_com_margin_m"] >= 0.03, balance
    assert slip["slip_translation_m"] > 0.005, slip  # the box really slipped in the hand
    assert summary["final_state"] == "done"
