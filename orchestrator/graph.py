"""The launch graph (``graph.toml``): which processes make up a system, with which config.

```toml
[[process]]
name = "controller"                                  # process name = the component's name
component = "components.controller:ControllerComponent"
config = { gain = 2.0 }
replay = "rerun"                                     # or "substitute" (republish recorded)
```
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

DEFAULT_GRAPH = Path(__file__).with_name("graph.toml")
DEMO_GRAPH = Path(__file__).with_name("demo_graph.toml")


class GraphError(Exception):
    """A launch graph that cannot be used; the message names the file and the entry."""


@dataclass(frozen=True)
class ProcessEntry:
    """One process of the graph."""

    name: str
    component: str
    config: Mapping[str, Any] = field(default_factory=dict)
    replay: Literal["rerun", "substitute"] = "rerun"


@dataclass(frozen=True)
class LaunchGraph:
    """All processes of a system (the recorder is implicit: every run has one)."""

    path: Path
    processes: tuple[ProcessEntry, ...]

    def entry(self, name: str) -> ProcessEntry:
        for p in self.processes:
            if p.name == name:
                return p
        raise GraphError(f"{self.path}: no process {name!r}; processes: {self.names()}")

    def names(self) -> list[str]:
        return [p.name for p in self.processes]


def _entry(path: Path, index: int, raw: Mapping[str, Any]) -> ProcessEntry:
    where = f"{path}: process[{index}]"
    unknown = set(raw) - {"name", "component", "config", "replay"}
    if unknown:
        raise GraphError(f"{where}: unknown field(s) {sorted(unknown)}")
    for key in ("name", "component"):
        if not isinstance(raw.get(key), str) or not raw[key]:
            raise GraphError(f"{where}: field {key!r} must be a non-empty string")
    if ":" not in raw["component"]:
        raise GraphError(f"{where}: component must be 'package.module:ClassName'")
    config = raw.get("config", {})
    if not isinstance(config, dict):
        raise GraphError(f"{where}: field 'config' must be a table")
    replay = raw.get("replay", "rerun")
    if replay not in ("rerun", "substitute"):
        raise GraphError(f"{where}: field 'replay' must be 'rerun' or 'substitute'")
    return ProcessEntry(raw["name"], raw["component"], config, replay)


def load_graph(path: Path = DEFAULT_GRAPH) -> LaunchGraph:
    """Read and validate a launch graph. Raises GraphError naming the file and field."""
    try:
        data = tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise GraphError(f"{path}: {exc}") from exc
    raw = data.get("process")
    if not isinstance(raw, list) or not raw:
        raise GraphError(f"{path}: expected one or more [[process]] tables")
    entries = tuple(_entry(Path(path), i, r) for i, r in enumerate(raw))
    names = [e.name for e in entries]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise GraphError(f"{path}: duplicate process names {duplicates}")
    if "recorder" in names:
        raise GraphError(f"{path}: 'recorder' is implicit and may not be declared")
    return LaunchGraph(Path(path), entries)
