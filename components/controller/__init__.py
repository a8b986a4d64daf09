"""The controller library: tasks, hierarchical QP, synthesis table and the task controller."""

from components.controller.command import (
    Command,
    ControllerConfig,
    ControllerState,
    HeldMeasurement,
    Measurement,
    TaskError,
)
from components.controller.control_space import ControlSpace
from components.controller.delay import (
    StampedConfiguration,
    compensate_delay,
    configuration_at,
    push_configuration,
)
from components.controller.errors import (
    ControllerError,
    InvalidControllerConfig,
    ShapeMismatch,
    UnknownEdgeKind,
    UnknownTaskFrame,
)
from components.controller.hqp import HqpConfig, HqpLevel, HqpResult, HqpWorkspace, solve_hqp
from components.controller.limits import (
    Bounds,
    LimitsConfig,
    build_limit_tables,
    compute_command_bounds,
)
from components.controller.synthesis import (
    EDGE_KIND_ROLES,
    GRIPPER_IN_HANDLE,
    OBJECT_IN_SURFACE,
    HumanoidFrames,
    PartFrames,
    SynthesisGains,
    build_controller,
)
from components.controller.task_controller import TaskController
from components.controller.tasks import (
    BaseTrajectoryTask,
    ComTask,
    FramePoseTask,
    PostureTask,
    Reference,
    RelativePoseTask,
    Task,
    TaskTerms,
)

__all__ = [
    "EDGE_KIND_ROLES",
    "GRIPPER_IN_HANDLE",
    "OBJECT_IN_SURFACE",
    "BaseTrajectoryTask",
    "Bounds",
    "ComTask",
    "Command",
    "ControlSpace",
    "ControllerConfig",
    "ControllerError",
    "ControllerState",
    "FramePoseTask",
    "HeldMeasurement",
    "HqpConfig",
    "HqpLevel",
    "HqpResult",
    "HqpWorkspace",
    "HumanoidFrames",
    "InvalidControllerConfig",
    "LimitsConfig",
    "Measurement",
    "PartFrames",
    "PostureTask",
    "Reference",
    "RelativePoseTask",
    "ShapeMismatch",
    "StampedConfiguration",
    "SynthesisGains",
    "Task",
    "TaskController",
    "TaskError",
    "TaskTerms",
    "UnknownEdgeKind",
    "UnknownTaskFrame",
    "build_controller",
    "build_limit_tables",
    "compensate_delay",
    "compute_command_bounds",
    "configuration_at",
    "push_configuration",
    "solve_hqp",
]
