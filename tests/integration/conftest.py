"""Real processes on a hermetic loopback bus: per-test run ids and ports, multicast off."""

from __future__ import annotations

import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

from orchestrator.graph import DEMO_GRAPH, load_graph
from orchestrator.launcher import Launcher, RunPlan


@contextmanager
def demo_launch(
    out: Path, *, seed: int = 0, seconds: float | None = 1.0, start: bool = True, **kw: Any
) -> Iterator[Launcher]:
    """The demo graph (one-joint sim + P controller) as real processes, stopped on exit."""
    plan = RunPlan(
        graph=load_graph(DEMO_GRAPH),
        run_id=f"t{secrets.token_hex(4)}",
        out_dir=out,
        seed=seed,
        until_ns=None if seconds is None else int(seconds * 1e9),
        metadata={"test": "integration"},
        **kw,
    )
    launcher = Launcher(plan)
    try:
        if start:
            launcher.start()
        yield launcher
    finally:
        launcher.stop()


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if "tests/integration" in str(item.fspath):
            item.add_marker(pytest.mark.integration)
