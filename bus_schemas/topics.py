"""The one table from topics to message types, and the key-expression builder.

A key is ``<prefix>/<run_id>/<topic>`` and a topic is ``<component>/<noun>``: the run id
namespaces every run, so two runs on one machine never hear each other. Topics every
component has (step traces, faults, events, counters) are listed once, for any component.
"""

from __future__ import annotations

from typing import Final

import msgspec

from bus_schemas.control import GripperCommand, JointCommand, JointState, RootEstimate, TaskErrors
from bus_schemas.execution import FsmState, SegmentActivation
from bus_schemas.planning import Plan, PlanFailed, PlanRequest
from bus_schemas.runtime import ComponentStats, Event, Fault, StepTrace
from bus_schemas.sim import GroundTruth, HumanoidTruth, SampledFaults
from bus_schemas.vision import CameraImage, ObjectPoses, TagDetections

DEFAULT_PREFIX: Final = "mm"

TOPICS: Final[dict[str, tuple[type[msgspec.Struct], ...]]] = {
    "sim/joint_state": (JointState,),
    "sim/image": (CameraImage,),
    "sim/ground_truth": (GroundTruth,),
    "sim/faults": (SampledFaults,),
    "sim/root_estimate": (RootEstimate,),  # free-floating robots only
    "sim/humanoid_truth": (HumanoidTruth,),  # humanoids only
    "controller/command": (JointCommand,),
    "controller/gripper": (GripperCommand,),
    "controller/task_errors": (TaskErrors,),
    "vision/tag_detections": (TagDetections,),
    "vision/object_poses": (ObjectPoses,),
    "fsm/plan_request": (PlanRequest,),
    "fsm/activation": (SegmentActivation,),
    "fsm/state": (FsmState,),
    "planner/plan": (Plan, PlanFailed),
}

# Topics of every component: "<component>/<noun>" for any component name.
COMMON_TOPICS: Final[dict[str, tuple[type[msgspec.Struct], ...]]] = {
    "step_trace": (StepTrace,),
    "fault": (Fault,),
    "event": (Event,),
    "stats": (ComponentStats,),
}


class UnknownTopic(KeyError):
    """A topic that is not in the table."""

    def __init__(self, topic: str) -> None:
        super().__init__(
            f"topic {topic!r} is not in bus_schemas.topics; known: {sorted(TOPICS)} "
            f"and <component>/{{{','.join(sorted(COMMON_TOPICS))}}}"
        )


def types_of(topic: str) -> tuple[type[msgspec.Struct], ...]:
    """The message types allowed on a topic. Raises UnknownTopic."""
    if topic in TOPICS:
        return TOPICS[topic]
    component, _, noun = topic.rpartition("/")
    if component and "/" not in component and noun in COMMON_TOPICS:
        return COMMON_TOPICS[noun]
    raise UnknownTopic(topic)


def key_of(prefix: str, run_id: str, topic: str) -> str:
    """The full key expression of a topic in a run, e.g. ``mm/r42/sim/joint_state``."""
    return f"{prefix}/{run_id}/{topic}"


def topic_of(prefix: str, run_id: str, key: str) -> str:
    """Inverse of `key_of`. Raises ValueError if the key is not in the run's namespace."""
    head = f"{prefix}/{run_id}/"
    if not key.startswith(head):
        raise ValueError(f"key {key!r} is not under {head!r}")
    return key[len(head) :]
