"""Loading a scenario in a component's constructor: a bad file fails the launch, named."""

from __future__ import annotations

from pathlib import Path

from components.runtime.contract import ComponentError
from components.scenario.errors import ScenarioError
from components.scenario.loader import load_scenario
from components.scenario.scenario import Scenario


def scenario_for(component: str, path: str | Path) -> Scenario:
    """The scenario of a component's config.

    Raises:
        ComponentError: Naming the component and the file, when it cannot be read or is invalid.
    """
    try:
        return load_scenario(Path(path))
    except (ScenarioError, OSError) as exc:
        raise ComponentError(f"{component}: scenario {str(path)!r}: {exc}") from exc
