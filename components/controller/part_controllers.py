"""The task controller of each plan part, built from the synthesis table once and reused.

A part's controller is a pure function of (edge kind, handle, open loop) and of the scenario
(robot, tool tip, nominal hole poses), so it is cached on this read-only object: a cache hit
returns exactly what a fresh build would, which keeps steps deterministic. The controller
STATE (configuration history, held measurement) is not here: it lives in the component state.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from components.controller.command import ControllerConfig
from components.controller.errors import InvalidControllerConfig, UnknownEdgeKind
from components.controller.synthesis import (
    EDGE_KIND_ROLES,
    GRIPPER_IN_HANDLE,
    PartFrames,
    SynthesisGains,
    build_controller,
)
from components.controller.task_controller import TaskController
from components.robot_model import RobotModel
from components.scenario import Scenario

FloatArray = npt.NDArray[np.float64]


class HoleTarget(NamedTuple):
    """A hole of the part as a handle: its name and nominal poses (4x4, m)."""

    name: str
    T_part_hole: FloatArray
    T_world_hole: FloatArray


def uses_measured_task(kind: str) -> bool:
    """Whether parts of this edge kind have the measured gripper-in-handle task."""
    return GRIPPER_IN_HANDLE in EDGE_KIND_ROLES.get(kind, ())


class PartControllers:
    """Builds and caches the `TaskController` of each (kind, handle, open loop).

    Args:
        robot: Robot model (from the scenario's robot spec).
        scenario: Gives the tool-tip frame and the part's holes.
        gains: Task gains of the synthesis.
        config: Settings shared by every part's controller.
    """

    def __init__(
        self,
        robot: RobotModel,
        scenario: Scenario,
        gains: SynthesisGains,
        config: ControllerConfig,
    ) -> None:
        self.robot = robot
        self.scenario = scenario
        self.gains = gains
        self.config = config
        self.tip_frame = scenario.tool.tip_frame
        self._cache: dict[tuple[str, str, bool], TaskController] = {}
        part = scenario.part
        self._holes = {
            f"{part.name}/{h.name}": HoleTarget(h.name, h.T_part_hole(), part.T_world_hole(h.name))
            for h in part.holes
        }

    def hole(self, handle: str) -> HoleTarget:
        """The hole a plan handle names (``<part>/<hole>``, as the planner names them).

        Raises:
            InvalidControllerConfig: If the handle is not a hole of the scenario's part.
        """
        hole = self._holes.get(handle)
        if hole is None:
            raise InvalidControllerConfig(
                f"handle {handle!r} is not a hole of the part; holes: {sorted(self._holes)}"
            )
        return hole

    def get(self, kind: str, handle: str, open_loop: bool) -> TaskController:
        """The controller of a part.

        Args:
            kind: Edge kind (a key of `EDGE_KIND_ROLES`).
            handle: The part's handle (needed by kinds with a gripper-in-handle task).
            open_loop: Without the measured task.

        Raises:
            UnknownEdgeKind: For a kind the synthesis table does not know.
            InvalidControllerConfig: For a handle that is not a hole of the part.
        """
        key = (kind, handle if uses_measured_task(kind) else "", open_loop)
        controller = self._cache.get(key)
        if controller is None:
            controller = TaskController(self.robot, self._levels(*key), self.config)
            self._cache[key] = controller
        return controller

    def _levels(self, kind: str, handle: str, open_loop: bool) -> tuple:
        if kind not in EDGE_KIND_ROLES:
            raise UnknownEdgeKind(kind, EDGE_KIND_ROLES)
        frames = PartFrames()
        if uses_measured_task(kind):
            T = self.hole(handle).T_world_hole
            frames = PartFrames(
                gripper_frame=self.tip_frame, T_world_handle=tuple(tuple(r) for r in T.tolist())
            )
        return build_controller(self.robot, kind, frames, open_loop=open_loop, gains=self.gains)
