"""The union of every message type, and the table from schema tag to type."""

from __future__ import annotations

from typing import Final

import msgspec

from bus_schemas.control import GripperCommand, JointCommand, JointState, RootEstimate, TaskErrors
from bus_schemas.execution import FsmState, SegmentActivation
from bus_schemas.planning import Plan, PlanFailed, PlanRequest
from bus_schemas.runtime import ComponentStats, Event, Fault, StepTrace
from bus_schemas.sim import GroundTruth, HumanoidTruth, SampledFaults
from bus_schemas.vision import CameraImage, ObjectPoses, TagDetections

Message = (
    JointState
    | JointCommand
    | TaskErrors
    | GripperCommand
    | CameraImage
    | TagDetections
    | ObjectPoses
    | PlanRequest
    | Plan
    | PlanFailed
    | SegmentActivation
    | FsmState
    | GroundTruth
    | SampledFaults
    | StepTrace
    | Fault
    | Event
    | ComponentStats
    | RootEstimate
    | HumanoidTruth
)

ALL_TYPES: Final[tuple[type[msgspec.Struct], ...]] = Message.__args__  # type: ignore[attr-defined]

MESSAGE_TYPES: Final[dict[str, type[msgspec.Struct]]] = {
    t.__struct_config__.tag: t
    for t in ALL_TYPES  # type: ignore[misc]
}


def tag_of(message_type: type[msgspec.Struct]) -> str:
    """The schema tag, e.g. ``control.JointState/1``."""
    tag = message_type.__struct_config__.tag
    assert isinstance(tag, str)
    return tag
