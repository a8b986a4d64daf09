"""Scenario files: the user's description of a task, shared by planner, controller, vision and sim.

`load_scenario(path)` returns a validated `Scenario` of frozen dataclasses; every error is a
`ScenarioError` naming the file, the field path and what was expected. The format is
documented in `scenarios/README.md`.
"""

from components.scenario.errors import ScenarioError
from components.scenario.faults import (
    BaseLocalisationFault,
    CameraIntrinsicsFault,
    DroppedFramesFault,
    EncoderOffsetFault,
    Faults,
    ImageNoiseFault,
    TagOcclusion,
    ToolOffsetFault,
)
from components.scenario.geometry import Pose, homogeneous, rpy_matrix
from components.scenario.loader import (
    FORMAT_VERSION,
    load_scenario,
    parse_scenario,
    parse_scenario_text,
)
from components.scenario.objects import Bit, Box, Hole, Obstacle, Part, Tag, TagPlacement, Tool
from components.scenario.scenario import Scenario
from components.scenario.settings import BasePose, CameraSettings, RobotSettings, Timing

__all__ = [
    "FORMAT_VERSION",
    "BaseLocalisationFault",
    "BasePose",
    "Bit",
    "Box",
    "CameraIntrinsicsFault",
    "CameraSettings",
    "DroppedFramesFault",
    "EncoderOffsetFault",
    "Faults",
    "Hole",
    "ImageNoiseFault",
    "Obstacle",
    "Part",
    "Pose",
    "RobotSettings",
    "Scenario",
    "ScenarioError",
    "Tag",
    "TagOcclusion",
    "TagPlacement",
    "Timing",
    "Tool",
    "ToolOffsetFault",
    "homogeneous",
    "load_scenario",
    "parse_scenario",
    "parse_scenario_text",
    "rpy_matrix",
]
