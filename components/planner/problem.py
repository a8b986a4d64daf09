"""A planning problem: the model with handle frames, collision checker, graph and limits."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.collision import CollisionChecker
from components.planner.config import PlannerConfig
from components.planner.constraint_graph import ConstraintGraph
from components.planner.projector import JointBounds
from components.robot_model import RobotModel


@dataclass(frozen=True)
class HandleFrame:
    """A handle of a fixed part, in the world.

    Attributes:
        name: Handle name (graph name).
        hole: Name of the hole it stands for (reported in failures).
        frame_id: Frame id in the planning model (a world-fixed frame at the grasp).
        symmetric: Rotation about the approach axis (z) is free.
        pregrasp_distance_m: Distance of the pre-grasp behind the grasp along z, in metres.
    """

    name: str
    hole: str
    frame_id: int
    symmetric: bool
    pregrasp_distance_m: float


@dataclass(frozen=True)
class CameraModel:
    """The head camera, for visibility checks.

    Attributes:
        frame_id: Optical frame id (x right, y down, z forward).
        intrinsics: (fx, fy, cx, cy) in pixels.
        size_px: (width, height) in pixels.
    """

    frame_id: int
    intrinsics: tuple[float, float, float, float]
    size_px: tuple[int, int]


class ToolTag(NamedTuple):
    """A tag on the tool: its frame in the model (z out of the face) and its size (m)."""

    frame_id: int
    size_m: float


@dataclass(frozen=True, eq=False)
class PlanningProblem:
    """Everything the search needs, built once per scenario (read-only afterwards).

    Attributes:
        robot: The shared robot model (its `model` has no handle frames).
        model: Copy of the robot's pinocchio model with world-fixed handle and target frames.
        graph: The constraint graph.
        checker: Collision checker on `model`.
        bounds: Joint position limits.
        servo_bounds: Tighter limits for pre-grasp and approach configurations.
        q_start: (nq,) start configuration (arm folded).
        home: (n_actuated,) folded posture, actuated-joint order.
        postures: The scenario's other named postures (name, (n_actuated,)), in file order:
            seeds of pre-grasp projections and via points of arm motions.
        gripper: Graph name of the gripper (the tool tip).
        gripper_frame_id: Its frame id.
        handles: Handles to visit, in task order.
        camera: The head camera.
        look_target_frame_id: World-fixed frame at the centre of the part's tags.
        tag_corners_world: (n, 3) corners of the part's tags in the world, in metres.
        tool_tags: The tool's tags (frames on the robot): vision must see them too.
        v_max: (nv,) velocity limits used by the time parameterisation.
        a_max: (nv,) acceleration limits.
        config: Planner settings.
    """

    robot: RobotModel
    model: pin.Model
    graph: ConstraintGraph
    checker: CollisionChecker
    bounds: JointBounds
    servo_bounds: JointBounds
    q_start: npt.NDArray[np.float64]
    home: npt.NDArray[np.float64]
    postures: tuple[tuple[str, npt.NDArray[np.float64]], ...]
    gripper: str
    gripper_frame_id: int
    handles: tuple[HandleFrame, ...]
    camera: CameraModel
    look_target_frame_id: int
    tag_corners_world: npt.NDArray[np.float64]
    tool_tags: tuple[ToolTag, ...]
    v_max: npt.NDArray[np.float64]
    a_max: npt.NDArray[np.float64]
    config: PlannerConfig

    @property
    def arm_v(self) -> npt.NDArray[np.int64]:
        """Velocity indices of the actuated joints (torso, arm, head)."""
        return np.array(self.robot.actuated_v_index, dtype=np.int64)

    @property
    def arm_q(self) -> npt.NDArray[np.int64]:
        return np.array(self.robot.actuated_q_index, dtype=np.int64)

    def with_home(self, q: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """`q` with the actuated joints at the folded posture (base unchanged)."""
        out = q.copy()
        out[self.arm_q] = self.home
        return out

    def handle(self, name: str) -> HandleFrame:
        return next(h for h in self.handles if h.name == name)
