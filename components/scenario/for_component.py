"""Loading a scenario in a component's constructor: a bad file fails the launch, named."""

from __future__ import annotations

from pathlib import Path

from components.runtime.contract import ComponentError
from components.scenario.errors import ScenarioError
from components.scenario.loader import load_scenario
from components.scenario.scenario import Scenario
from components.scenario.task import TaskKind


def scenario_for(
    component: str, path: str | Path, tasks: tuple[TaskKind, ...] = ("deburring",)
) -> Scenario:
    """The scenario of a component's config, checked to be a task the component handles.

    Raises:
        ComponentError: Naming the component and the file, when it cannot be read, is invalid,
            or is a task the component does not handle (yet).
    """
    try:
        scenario = load_scenario(Path(path))
    except (ScenarioError, OSError) as exc:
        raise ComponentError(f"{component}: scenario {str(path)!r}: {exc}") from exc
    if scenario.task.kind not in tasks:
        raise ComponentError(
            f"{component}: scenario {str(path)!r} is a {scenario.task.kind} task; this "
            f"component handles {', '.join(tasks)} only"
        )
    return scenario
