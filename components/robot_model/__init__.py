"""The robot model shared by the planner, the controller and the simulator (one URDF, one build)."""

from components.robot_model.paths import RobotModelError, description_file, robots_dir
from components.robot_model.robot_model import (
    RobotModel,
    UnknownFrame,
    build_robot_model,
    link_names,
    reference_configuration,
    reference_posture,
    srdf_path,
)
from components.robot_model.robot_spec import (
    ROBOT_SPECS,
    ExtraFrame,
    RobotSpec,
    talos_spec,
    tiago_spec,
)
from components.robot_model.urdf_sanitize import sanitize_urdf

__all__ = [
    "ROBOT_SPECS",
    "ExtraFrame",
    "RobotModel",
    "RobotModelError",
    "RobotSpec",
    "UnknownFrame",
    "build_robot_model",
    "description_file",
    "link_names",
    "reference_configuration",
    "reference_posture",
    "robots_dir",
    "sanitize_urdf",
    "srdf_path",
    "talos_spec",
    "tiago_spec",
]
