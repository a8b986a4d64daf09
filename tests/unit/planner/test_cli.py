"""`python -m orchestrator plan` and `graph`: the functions behind them, the argparse hook."""

from __future__ import annotations

from pathlib import Path

import pytest

from bus_schemas import Plan, decode
from orchestrator.__main__ import main
from orchestrator.plan_cli import graph_command, plan_command
from tests.unit.planner.conftest import SCENARIO


def test_plan_writes_the_plan_message_and_prints_the_parts(tmp_path: Path, capsys) -> None:
    out = tmp_path / "plan.msgpack"
    assert plan_command(SCENARIO, out, 1) == 0
    plan = decode(out.read_bytes(), "planner/plan", Plan)
    assert plan.header.source == "planner" and len(plan.parts) == 14
    table = capsys.readouterr().out.splitlines()
    assert table[0].split() == ["#", "edge", "kind", "start_s", "duration_s"]
    rows = [line.split() for line in table[1 : 1 + len(plan.parts)]]
    for i, (row, part) in enumerate(zip(rows, plan.parts, strict=True)):
        assert int(row[0]) == i and row[-3] == part.kind
        assert float(row[-2]) == pytest.approx(part.t_start_s, abs=1e-3)
        assert float(row[-1]) == pytest.approx(part.t_end_s - part.t_start_s, abs=1e-3)


def test_plan_failure_is_printed_and_exits_1(tmp_path: Path, capsys) -> None:
    text = SCENARIO.read_text(encoding="utf-8")
    bad = tmp_path / "far.toml"  # the part 1.6 m higher: every hole out of reach
    bad.write_text(text.replace("xyz_m = [2.2, 0.0, 1.0]", "xyz_m = [2.2, 0.0, 2.6]"))
    out = tmp_path / "plan.msgpack"
    assert plan_command(bad, out, 0) == 1
    assert "plan failed: h1: out_of_reach" in capsys.readouterr().err
    assert not out.exists()
    assert plan_command(tmp_path / "missing.toml", out, 0) == 1
    assert "cannot read" in capsys.readouterr().err


def test_graph_writes_dot(tmp_path: Path) -> None:
    out = tmp_path / "graph.dot"
    assert graph_command(SCENARIO, out) == 0
    dot = out.read_text()
    assert dot.startswith("digraph constraint_graph {")
    assert dot.count("->") == 17 and '"drill_tip grasps part/h3"' in dot


def test_subcommands_are_wired_into_the_orchestrator(tmp_path: Path) -> None:
    assert main(["graph", str(SCENARIO), "--out", str(tmp_path / "g.dot")]) == 0
    assert (tmp_path / "g.dot").exists()
    with pytest.raises(SystemExit):
        main(["plan", str(SCENARIO)])  # --out is required
