"""Every message type of the system, once: fields, version tag, topic, JSON Schema.

Messages are frozen msgspec Structs tagged ``"<domain>.<Name>/<major>"``; the tag travels in
the payload's ``type`` field. `encode` is canonical, `decode` validates and raises
`SchemaError` naming the key, schema and field.
"""

from bus_schemas.codec import SchemaError, decode, encode, schema_tag
from bus_schemas.control import (
    GripperCommand,
    JointCommand,
    JointState,
    RootEstimate,
    TaskError,
    TaskErrors,
)
from bus_schemas.execution import FsmState, SegmentActivation
from bus_schemas.geometry import NamedPose, Pose, Pose2D
from bus_schemas.header import Header, MsgRef
from bus_schemas.messages import ALL_TYPES, MESSAGE_TYPES, Message, tag_of
from bus_schemas.ndarray import NDArray, from_numpy
from bus_schemas.planning import Plan, PlanFailed, PlanPart, PlanRequest, Trajectory
from bus_schemas.runtime import ComponentStats, Event, Fault, KeyCounters, StepTrace
from bus_schemas.schema_export import json_schema
from bus_schemas.sim import Contact, GroundTruth, HumanoidTruth, SampledFaults
from bus_schemas.topics import DEFAULT_PREFIX, TOPICS, UnknownTopic, key_of, topic_of, types_of
from bus_schemas.vision import (
    CameraImage,
    CameraIntrinsics,
    ObjectPose,
    ObjectPoses,
    TagDetection,
    TagDetections,
)

__all__ = [
    "ALL_TYPES",
    "DEFAULT_PREFIX",
    "MESSAGE_TYPES",
    "TOPICS",
    "CameraImage",
    "CameraIntrinsics",
    "ComponentStats",
    "Contact",
    "Event",
    "Fault",
    "FsmState",
    "GripperCommand",
    "GroundTruth",
    "Header",
    "HumanoidTruth",
    "JointCommand",
    "JointState",
    "KeyCounters",
    "Message",
    "MsgRef",
    "NDArray",
    "NamedPose",
    "ObjectPose",
    "ObjectPoses",
    "Plan",
    "PlanFailed",
    "PlanPart",
    "PlanRequest",
    "Pose",
    "Pose2D",
    "RootEstimate",
    "SampledFaults",
    "SchemaError",
    "SegmentActivation",
    "StepTrace",
    "TagDetection",
    "TagDetections",
    "TaskError",
    "TaskErrors",
    "Trajectory",
    "UnknownTopic",
    "decode",
    "encode",
    "from_numpy",
    "json_schema",
    "key_of",
    "schema_tag",
    "tag_of",
    "topic_of",
    "types_of",
]
