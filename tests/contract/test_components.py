"""Every process of the launch graph honours the component contract (STYLE §5.14)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from bus_schemas import encode
from components.runtime import Stepper, build_component, component_seed
from orchestrator.graph import DEFAULT_GRAPH, ProcessEntry, load_graph
from orchestrator.launch import LaunchOptions, process_configs

GRAPH = load_graph(DEFAULT_GRAPH)
CONFIGS = process_configs(GRAPH, LaunchOptions(scenario=Path("scenarios/deburring.toml")))
# The simulator builds a SAPIEN world: it belongs to the `sim` test set.
ENTRIES = [
    pytest.param(e, id=e.name, marks=[pytest.mark.sim] if e.name == "sim" else [])
    for e in GRAPH.processes
]


def build(entry: ProcessEntry) -> Any:
    return build_component(entry.component, CONFIGS[entry.name])


@pytest.mark.parametrize("entry", ENTRIES)
def test_component_builds_with_its_graph_name(entry: ProcessEntry) -> None:
    assert build(entry).spec.name == entry.name


@pytest.mark.sim
def test_every_input_has_exactly_one_producer_in_the_graph() -> None:
    components = {e.name: build(e) for e in GRAPH.processes}
    producers: dict[str, list[str]] = {}
    for name, component in components.items():
        for topic in component.spec.outputs:
            producers.setdefault(topic, []).append(name)
            assert topic.split("/", 1)[0] == name, f"{name} publishes on another's topic {topic}"
    for name, component in components.items():
        for topic, spec in component.spec.inputs.items():
            if spec.policy == "barrier":
                assert producers.get(topic) and len(producers[topic]) == 1, (name, topic)


@pytest.mark.parametrize("entry", ENTRIES)
def test_first_step_is_deterministic(entry: ProcessEntry) -> None:
    runs = []
    for _ in range(2):
        component = build(entry)
        if component.spec.period_ns == 0:
            return  # event-driven: nothing happens without an input (replay tests cover it)
        stepper = Stepper(component)
        state = component.initial_state(component_seed(3, entry.name))
        result = stepper.run(state, [], 0)
        runs.append(b"".join(encode(m) for _, m in result.published) + encode(result.trace))
    assert runs[0] == runs[1], f"{entry.name}: same (empty) inputs and seed, different outputs"
