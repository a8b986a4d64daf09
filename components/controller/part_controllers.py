"""The task controller of each plan part, built from the synthesis table once and reused.

A part's controller is a pure function of (edge kind, edge target, open loop) and of the
scenario (robot, edge targets of its task: `edge_targets.py`), so it is cached on this
read-only object: a cache hit returns exactly what a fresh build would, which keeps steps
deterministic. The controller STATE (configuration history, held measurement) is not here: it
lives in the component state.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from bus_schemas import PlanPart
from components.controller.command import ControllerConfig
from components.controller.edge_targets import EdgeTarget, EdgeTargets
from components.controller.errors import UnknownEdgeKind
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
from components.robot_model import RobotModel

FloatArray = npt.NDArray[np.float64]


def measured_role(kind: str) -> str | None:
    """The measured edge task of parts of this edge kind (None: none, or unknown kind)."""
    roles = EDGE_KIND_ROLES.get(kind, ())
    return next((r for r in roles if r in (GRIPPER_IN_HANDLE, OBJECT_IN_SURFACE)), None)


def uses_measured_task(kind: str) -> bool:
    """Whether parts of this edge kind have a measured edge task."""
    return measured_role(kind) is not None


class PartControllers:
    """Builds and caches the `TaskController` of each (kind, edge target, open loop).

    Args:
        robot: Robot model (from the scenario's robot spec).
        targets: The edge targets of the scenario's task.
        gains: Task gains of the synthesis.
        config: Settings shared by every part's controller.
        humanoid: Feet and CoM axes of a free-flyer's system task.
    """

    def __init__(
        self,
        robot: RobotModel,
        targets: EdgeTargets,
        gains: SynthesisGains,
        config: ControllerConfig,
        humanoid: HumanoidFrames | None = None,
    ) -> None:
        self.robot = robot
        self.targets = targets
        self.gains = gains
        self.config = config
        self.humanoid = humanoid or HumanoidFrames()
        self._cache: dict[tuple[object, ...], TaskController] = {}

    def target(
        self, kind: str, part: PlanPart, T_world_object: FloatArray | None = None
    ) -> EdgeTarget | None:
        """The part's edge target (None for a kind without an edge task).

        Raises:
            InvalidControllerConfig: For a handle or gripper the scenario does not have.
        """
        role = measured_role(kind)
        return None if role is None else self.targets.target(role, part, T_world_object)

    def get(
        self,
        kind: str,
        part: PlanPart,
        open_loop: bool,
        T_world_object: FloatArray | None = None,
    ) -> TaskController:
        """The controller of a part.

        Args:
            kind: Edge kind (a key of `EDGE_KIND_ROLES`).
            part: The plan's part (its handle and gripper name the edge target).
            open_loop: Without the measured task.
            T_world_object: Planned pose of the still object the gripper approaches.

        Raises:
            UnknownEdgeKind: For a kind the synthesis table does not know.
            InvalidControllerConfig: For a handle or gripper the scenario does not have.
        """
        if kind not in EDGE_KIND_ROLES:
            raise UnknownEdgeKind(kind, EDGE_KIND_ROLES)
        target = self.target(kind, part, T_world_object)
        key = (kind, () if target is None else target.key, open_loop)
        controller = self._cache.get(key)
        if controller is None:
            frames = PartFrames() if target is None else target.frames
            levels = build_controller(
                self.robot,
                kind,
                frames,
                open_loop=open_loop,
                gains=self.gains,
                humanoid=self.humanoid,
            )
            controller = TaskController(self.robot, levels, self.config)
            self._cache[key] = controller
        return controller
