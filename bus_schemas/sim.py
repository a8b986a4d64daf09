"""Ground truth from the simulator: read by evaluation and visualisation, never by a controller."""

from __future__ import annotations

import msgspec

from bus_schemas.geometry import NamedPose, Pose, Pose2D
from bus_schemas.header import Header
from bus_schemas.record import Record


class Contact(Record, frozen=True):
    """A contact between two bodies: total normal force (N) and a point in the world (m)."""

    body_a: str
    body_b: str
    force_n: float
    point_m: tuple[float, float, float]


class GroundTruth(Record, frozen=True, tag="sim.GroundTruth/1"):
    """The true state of the world at one tick.

    Attributes:
        base_pose: True base pose (odometry reports it with the localisation error).
        joint_positions_rad: True joint positions (encoders add offsets), actuated order.
        objects: True poses of objects, frames of interest and the tool tip in the world.
        contacts: Contacts that involve the tool or held objects.
    """

    header: Header
    base_pose: Pose2D
    joint_positions_rad: tuple[float, ...]
    objects: tuple[NamedPose, ...] = ()
    contacts: tuple[Contact, ...] = ()


class SampledFaults(Record, frozen=True, tag="sim.SampledFaults/1"):
    """The faults the simulator drew for this run (published once, at the first tick)."""

    header: Header
    base_offset: Pose2D
    tool_offset: Pose
    encoder_offsets_rad: tuple[float, ...]
    # The bare `dict` factory (not dict[str, float]) keeps `"default": {}` in the JSON Schema;
    # pyright infers dict[Unknown, Unknown] from it.
    details: dict[str, float] = msgspec.field(default_factory=dict)  # pyright: ignore[reportUnknownVariableType]


class HumanoidTruth(Record, frozen=True, tag="sim.HumanoidTruth/1"):
    """The true balance and grasp state of a humanoid at one tick (with `GroundTruth`).

    Attributes:
        root_pose: True pose of the root frame in the world.
        tilt_rad: Angle between the root's z axis and the vertical.
        com_m: True centre of mass of the robot (PhysX's link masses), world frame.
        held_by: The gripper link holding the object ("" when nothing is held).
        held_object: Name of the held object ("" when nothing is held).
        held_handle: The handle it was grasped by.
        T_gripper_object: Pose of the held object in the holding link's frame (the grasp
            offset, slip included); None when nothing is held.
    """

    header: Header
    root_pose: Pose
    tilt_rad: float
    com_m: tuple[float, float, float]
    held_by: str = ""
    held_object: str = ""
    held_handle: str = ""
    T_gripper_object: Pose | None = None
