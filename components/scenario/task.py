"""What a scenario asks the robot to do: deburr holes with a held tool, or flip a box.

One scenario format, several tasks: `Scenario.task` says which, and holds what only that task
has (the held tool and the part with holes; or the box, the table and the box's goal pose).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from components.scenario.geometry import Pose
from components.scenario.objects import MovableObject, Part, Surface, Tool

TaskKind = Literal["deburring", "box_flip"]
TASK_KINDS: tuple[TaskKind, ...] = ("deburring", "box_flip")


@dataclass(frozen=True)
class DeburringTask:
    """Insert the bit of a held tool into the holes of a part (DESIGN §12).

    Attributes:
        tool: The tool held in the hand (nominal placement).
        part: The workpiece.
    """

    tool: Tool
    part: Part
    kind: TaskKind = "deburring"


@dataclass(frozen=True)
class BoxFlipTask:
    """Turn a box lying on a surface upside down and put it back down (DESIGN §1).

    Attributes:
        box: The box.
        surface: The surface it lies on and goes back to.
        goal_in_surface: Planned final `T_surface_box` (upside down).
    """

    box: MovableObject
    surface: Surface
    goal_in_surface: Pose
    kind: TaskKind = "box_flip"


Task = DeburringTask | BoxFlipTask
