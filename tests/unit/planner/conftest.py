"""Shared paths of the planner tests."""

from __future__ import annotations

from pathlib import Path

SCENARIO = Path(__file__).resolve().parents[3] / "scenarios" / "deburring.toml"
