"""Configuration overrides of a launch: the scenario placeholder and ``--set proc.key=value``."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from typing import Any

from orchestrator.graph import GraphError, LaunchGraph

SCENARIO_PLACEHOLDER = "{scenario}"


def parse_value(text: str) -> Any:
    """JSON when it parses (numbers, booleans, lists), else the string itself."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def parse_sets(sets: Iterable[str], graph: LaunchGraph) -> dict[str, dict[str, Any]]:
    """``controller.gain=3`` -> {"controller": {"gain": 3}}; dotted keys nest.

    Raises:
        GraphError: A malformed item or an unknown process, naming it.
    """
    out: dict[str, dict[str, Any]] = {}
    for item in sets:
        key, sep, value = item.partition("=")
        process, dot, path = key.partition(".")
        if not sep or not dot or not path:
            raise GraphError(f"--set {item!r}: expected PROCESS.KEY=VALUE, e.g. controller.gain=3")
        graph.entry(process)
        target = out.setdefault(process, {})
        *parents, leaf = path.split(".")
        for parent in parents:
            target = target.setdefault(parent, {})
        target[leaf] = parse_value(value)
    return out


def merge(base: Mapping[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    """Deep merge of two config tables (extra wins)."""
    out = dict(base)
    for key, value in extra.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge(out[key], value)
        else:
            out[key] = value
    return out


def substitute_scenario(config: Mapping[str, Any], scenario: str) -> dict[str, Any]:
    """Replace the scenario placeholder in a config's string values."""
    return {k: scenario if v == SCENARIO_PLACEHOLDER else v for k, v in config.items()}
