"""The launch graph and the launch's config overrides."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestrator.graph import DEFAULT_GRAPH, DEMO_GRAPH, GraphError, load_graph
from orchestrator.launch import LaunchOptions, process_configs
from orchestrator.overrides import merge, parse_sets


def test_the_system_graph_has_the_five_processes() -> None:
    graph = load_graph(DEFAULT_GRAPH)
    assert graph.names() == ["sim", "vision", "planner", "controller", "fsm"]
    assert load_graph(DEMO_GRAPH).names() == ["sim", "controller"]


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "one or more"),
        ('[[process]]\nname = "a"\n', "'component'"),
        ('[[process]]\nname = "a"\ncomponent = "nocolon"\n', "package.module:ClassName"),
        ('[[process]]\nname = "a"\ncomponent = "m:C"\ncolour = 1\n', "unknown field"),
        ('[[process]]\nname = "a"\ncomponent = "m:C"\n[[process]]\nname = "a"\ncomponent = "m:D"\n',
         "duplicate"),
        ('[[process]]\nname = "recorder"\ncomponent = "m:C"\n', "implicit"),
        ("[[process]\n", "graph.toml"),
    ],
)  # fmt: skip
def test_a_bad_graph_names_the_file_and_the_problem(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "graph.toml"
    path.write_text(text)
    with pytest.raises(GraphError, match=match):
        load_graph(path)


def test_sets_nest_parse_json_and_reject_unknown_processes() -> None:
    graph = load_graph(DEFAULT_GRAPH)
    sets = parse_sets(["controller.gain=3", 'fsm.goal=["h1"]', "sim.a.b=x"], graph)
    assert sets == {"controller": {"gain": 3}, "fsm": {"goal": ["h1"]}, "sim": {"a": {"b": "x"}}}
    with pytest.raises(GraphError, match="no process 'nope'"):
        parse_sets(["nope.x=1"], graph)
    with pytest.raises(GraphError, match=r"PROCESS\.KEY=VALUE"):
        parse_sets(["controller=1"], graph)
    assert merge({"a": {"b": 1, "c": 2}}, {"a": {"c": 3}}) == {"a": {"b": 1, "c": 3}}


def test_process_configs_carry_scenario_seed_and_open_loop() -> None:
    graph = load_graph(DEFAULT_GRAPH)
    opts = LaunchOptions(
        scenario=Path("s.toml"), seed=4, open_loop=True, sets=("fsm.fsm.max_retries=0",)
    )
    configs = process_configs(graph, opts)
    assert configs["sim"]["scenario"] == "s.toml"
    assert configs["fsm"]["plan_seed"] == 4 and configs["fsm"]["fsm"]["max_retries"] == 0
    assert configs["controller"]["open_loop"] is True and configs["fsm"]["fsm"]["open_loop"] is True


def test_rerun_adds_the_live_viewer_sink(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from orchestrator.launch import with_viewer

    monkeypatch.delenv("DISPLAY", raising=False)
    graph = with_viewer(load_graph(DEFAULT_GRAPH), LaunchOptions(scenario=Path("s.toml")), tmp_path)
    viz = graph.entry("viz")
    assert viz.component == "components.viz.component:Viz"
    assert viz.config == {
        "scenario": "s.toml",
        "mode": "save",
        "save_path": str(tmp_path / "live.rrd"),
    }
    assert graph.names()[:-1] == load_graph(DEFAULT_GRAPH).names()
