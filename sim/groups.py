"""Collision groups: who touches whom (SAPIEN's g0 = "I am", g1 = "I touch" bit masks).

The robot does not collide with itself (the planner and controller keep it clear; PhysX
self-collision of Tiago's 64 shapes costs ~1 ms per step) nor with the floor (its base is
kinematic). The tool collides with the world (the part, its stand) but not with the robot
that holds it. Free objects (a box) collide with everything. A humanoid stands on the floor, so
it touches it; a held object touches the world like the tool.
"""

from __future__ import annotations

from typing import Final

ROBOT: Final = 1 << 0
WORLD: Final = 1 << 1
FREE: Final = 1 << 2
TOOL: Final = 1 << 3
FLOOR: Final = 1 << 4

ROBOT_GROUPS: Final = [ROBOT, WORLD | FREE, 0, 0]
TOOL_GROUPS: Final = [TOOL, WORLD | FREE, 0, 0]
WORLD_GROUPS: Final = [WORLD, ROBOT | TOOL | FREE, 0, 0]
FLOOR_GROUPS: Final = [FLOOR, FREE, 0, 0]
FREE_GROUPS: Final = [FREE, ROBOT | TOOL | WORLD | FREE | FLOOR, 0, 0]
HUMANOID_GROUPS: Final = [ROBOT, WORLD | FREE | FLOOR, 0, 0]
HELD_GROUPS: Final = [TOOL, WORLD | FREE | FLOOR, 0, 0]
