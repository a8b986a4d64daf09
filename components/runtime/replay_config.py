"""What replay needs to rebuild a component: its recorded process entry, overrides and seed.

The launcher writes a metadata record ``run`` with ``run_id``, ``seed`` and ``processes``, a
JSON object ``{name: {component: "pkg.mod:Class", config: {...}, replay: "rerun"}}``.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, cast


class ReplayError(Exception):
    """A replay that cannot run: bad recording, unknown component, bad override."""


@dataclass(frozen=True)
class ProcessRecord:
    """One process as the recording describes it.

    Attributes:
        name: Process name (the `<component>` of its topics).
        component: ``package.module:ClassName``.
        config: The config it ran with (the graph's, with the run's overrides).
        replay: ``rerun`` (deterministic) or ``substitute`` (republished, not re-run).
    """

    name: str
    component: str
    config: Mapping[str, Any] = field(default_factory=lambda: {})  # typed, unlike a bare `dict`
    replay: Literal["rerun", "substitute"] = "rerun"


@dataclass(frozen=True)
class RunRecord:
    """The run's metadata: id, seed and processes."""

    run_id: str
    seed: int
    processes: Mapping[str, ProcessRecord]

    def process(self, name: str) -> ProcessRecord:
        """The named process. Raises ReplayError naming the processes that are there."""
        try:
            return self.processes[name]
        except KeyError:
            raise ReplayError(
                f"component {name!r} is not in the recording; it has: "
                f"{', '.join(sorted(self.processes)) or '(none)'}"
            ) from None


def parse_run_record(run: Mapping[str, str], where: str) -> RunRecord:
    """Read the ``run`` metadata record. Raises ReplayError naming what is missing."""
    if "processes" not in run:
        raise ReplayError(
            f"{where}: the run metadata has no 'processes' entry (keys: {sorted(run)}); "
            "it was not recorded by the launcher, so replay cannot rebuild its components"
        )
    try:
        raw = json.loads(run["processes"])
        seed = int(run.get("seed", "0"))
    except (json.JSONDecodeError, ValueError) as exc:
        raise ReplayError(f"{where}: unreadable run metadata: {exc}") from None
    if not isinstance(raw, dict):
        raise ReplayError(f"{where}: run metadata 'processes' is not a JSON object")
    entries = cast("dict[str, object]", raw)  # JSON object keys are strings
    processes = {name: _process_record(where, name, entry) for name, entry in entries.items()}
    return RunRecord(run_id=run.get("run_id", ""), seed=seed, processes=processes)


def _process_record(where: str, name: str, entry: object) -> ProcessRecord:
    fields = cast("dict[str, Any]", entry) if isinstance(entry, dict) else None
    if fields is None or not isinstance(fields.get("component"), str):
        raise ReplayError(f"{where}: process {name!r} has no 'component' in the metadata")
    return ProcessRecord(
        name=name,
        component=fields["component"],
        config=dict(fields.get("config") or {}),
        replay="substitute" if fields.get("replay") == "substitute" else "rerun",
    )


def parse_value(text: str) -> Any:
    """A ``--set`` value: JSON when it parses (``3.0``, ``true``, ``[1, 2]``), else a string."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def apply_overrides(config: Mapping[str, Any], sets: Iterable[str]) -> dict[str, Any]:
    """Apply ``key=value`` overrides (dotted keys reach into nested tables).

    Raises:
        ReplayError: An override without ``=`` or one that goes through a non-table value.
    """
    result: dict[str, Any] = json.loads(json.dumps(dict(config)))  # a deep copy
    for item in sets:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise ReplayError(f"--set {item!r}: expected key=value")
        node = result
        *parents, leaf = key.split(".")
        for i, part in enumerate(parents):
            child: object = node.setdefault(part, {})
            if not isinstance(child, dict):
                path = ".".join(parents[: i + 1])
                raise ReplayError(f"--set {item!r}: {path!r} is {child!r}, not a table")
            node = cast("dict[str, Any]", child)  # a deep copy of a JSON-like config
        node[leaf] = parse_value(text)
    return result
