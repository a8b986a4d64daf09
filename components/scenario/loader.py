"""`load_scenario`: read a TOML scenario file into a validated, immutable `Scenario`."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from components.scenario.errors import ScenarioError
from components.scenario.load_objects import (
    read_box_object,
    read_obstacles,
    read_part,
    read_pose,
    read_surface,
    read_tool,
)
from components.scenario.load_settings import read_camera, read_faults, read_robot, read_timing
from components.scenario.reader import TableReader
from components.scenario.scenario import Scenario
from components.scenario.task import TASK_KINDS, BoxFlipTask, DeburringTask, Task

FORMAT_VERSION = 1


def parse_scenario(data: dict[str, Any], file: str) -> Scenario:
    """Validate a parsed TOML document (see `scenarios/README.md` for the format).

    Args:
        data: The TOML document as a dict.
        file: Name used in error messages and kept as `Scenario.source`.

    Raises:
        ScenarioError: On a missing, mistyped, out-of-range or unknown field.
    """
    root = TableReader(data, file)
    head = root.table("scenario")
    version = head.integer("format_version")
    if version != FORMAT_VERSION:
        raise head.error("format_version", f"expected {FORMAT_VERSION}, got {version}")
    name, description = head.string("name"), head.string("description", "")
    head.finish()
    timing = read_timing(root.table("timing", {}))
    robot = read_robot(root.table("robot"))
    task = _read_task(root)
    tag_ids = [
        t.id
        for tags in (
            (task.part.tags, task.tool.tags)
            if isinstance(task, DeburringTask)
            else (task.surface.tags, task.box.tags)
        )
        for t in tags
    ]
    tag_ids += [t.id for link in robot.tagged_links for t in link.tags]
    if len(set(tag_ids)) != len(tag_ids):
        raise root.error("tags", f"tag ids must be unique across objects, got {tag_ids}")
    scenario = Scenario(
        name=name,
        description=description,
        source=file,
        robot=robot,
        timing=timing,
        camera=read_camera(root.table("camera", {}), timing),
        task=task,
        obstacles=read_obstacles(root),
        faults=read_faults(root, set(tag_ids)),
    )
    root.finish()
    return scenario


def _read_task(root: TableReader) -> Task:
    """The `[task]` table (default: deburring) and the objects of that task."""
    r = root.table("task", {})
    kind = r.string("kind", "deburring")
    if kind not in TASK_KINDS:
        raise r.error("kind", f"expected one of {list(TASK_KINDS)}, got {kind!r}")
    if kind == "deburring":
        r.finish()
        return DeburringTask(read_tool(root.table("tool")), read_part(root.table("part")))
    goal = read_pose(r, "goal_in_surface")
    r.finish()
    return BoxFlipTask(
        read_box_object(root.table("box")), read_surface(root.table("surface")), goal
    )


def parse_scenario_text(text: str, name: str) -> Scenario:
    """Validate a scenario given as TOML text (e.g. received in a plan request).

    Args:
        text: The TOML document.
        name: Stands for the file in error messages; kept as `Scenario.source`.

    Raises:
        ScenarioError: If the text is not TOML or does not validate.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(name, "", f"not valid TOML: {exc}") from exc
    return parse_scenario(data, name)


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file.

    Args:
        path: A TOML scenario file.

    Returns:
        The scenario (frozen dataclasses).

    Raises:
        ScenarioError: If the file is unreadable, not TOML, or does not validate; the
            message names the file, the field path and what is expected.
    """
    file = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(file, "", f"cannot read: {exc.strerror}") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(file, "", f"not valid TOML: {exc}") from exc
    return parse_scenario(data, file)
