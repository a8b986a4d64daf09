"""`controller/gripper` on Talos: close on the nearest handle of the box, or open; one event each.

A closing gripper takes whatever handle is between its fingers, whatever the command names:
the handle nearest to its grasp frame, grasped when within the handle's tolerance
(`BoxFlipWorld.close_gripper`). The grasp frame is the robot model's ``gripper_<side>_grasp``
when the spec has one (the planner's: between the fingertips), else the gripper link's frame.
The event says what happened, so a reader of the recording sees a missed grasp and by how
much: ``gripper_grasped`` / ``gripper_missed`` (with the distance and angle to that handle),
``gripper_released`` / ``gripper_opened`` (open with nothing held), ``gripper_refused`` (the
box is held already: one holder at a time, or an unknown gripper).
"""

from __future__ import annotations

import math
from typing import Final

from bus_schemas import Event, GripperCommand
from components.runtime.contract import stamp
from sim.box_flip_world import GRASP_ANGLE_TOLERANCE_RAD, BoxFlipWorld

SIDES: Final = ("left", "right")
# Gripper names a command may use: the side, the gripper link, or its grasp frame.
GRIPPERS: Final = {
    name: f"gripper_{side}_base_link"
    for side in SIDES
    for name in (side, f"gripper_{side}_base_link", f"gripper_{side}_grasp")
}


def apply_gripper(world: BoxFlipWorld, command: GripperCommand, now_ns: int) -> Event | None:
    """Close or open a gripper in `world` now; the event that reports it (None for the
    controller's per-tick "nothing to do" message, an empty gripper name)."""
    if not command.gripper:
        return None
    link = GRIPPERS.get(command.gripper)
    if link is None:
        return _event(
            now_ns,
            "gripper_refused",
            f"unknown gripper {command.gripper!r}; known: {sorted(GRIPPERS)}",
        )
    return _close(world, link, command, now_ns) if command.close else _open(world, link, now_ns)


def _event(now_ns: int, kind: str, message: str, **values: float) -> Event:
    return Event(header=stamp(now_ns), kind=kind, message=message, values=values)


def _close(world: BoxFlipWorld, link: str, command: GripperCommand, now_ns: int) -> Event:
    box = world.task.box
    if world.held is not None:
        return _event(
            now_ns,
            "gripper_refused",
            f"{link} close refused: {box.name} is held by {world.held_by} already "
            "(one holder at a time)",
        )
    handle, distance, angle = world.nearest_handle(link)
    asked = ""
    if command.handle and command.handle not in (handle, f"{box.name}/{handle}"):
        asked = f" (the command named {command.handle!r})"
    where = f"{distance * 1e3:.1f} mm, {math.degrees(angle):.1f} deg"
    if world.close_gripper(link, handle):
        return _event(
            now_ns,
            "gripper_grasped",
            f"{link} grasped {box.name}/{handle} at {where}{asked}",
            distance_m=distance,
            angle_rad=angle,
        )
    clearance = box.handle(handle).clearance_m
    return _event(
        now_ns,
        "gripper_missed",
        f"{link} closed on nothing: nearest handle {box.name}/{handle} at {where}, tolerance "
        f"{clearance * 1e3:.1f} mm, {math.degrees(GRASP_ANGLE_TOLERANCE_RAD):.1f} deg{asked}",
        distance_m=distance,
        angle_rad=angle,
    )


def _open(world: BoxFlipWorld, link: str, now_ns: int) -> Event:
    if world.held is not None and world.held_by == link:
        handle = world.held_handle
        world.open_gripper()
        return _event(now_ns, "gripper_released", f"{link} released {world.task.box.name}/{handle}")
    return _event(now_ns, "gripper_opened", f"{link} opened holding nothing")
