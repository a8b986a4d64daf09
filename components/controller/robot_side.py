"""The kinematic side of the humanoid's measurements and targets, from the controller's model.

Two things the box flip needs that the vision result alone does not give:

* the camera pose of a robot frame at an image's configuration (the gripper's grasp frame,
  which carries no tag): camera → frame through the head, torso and arm joints, so the root
  and its localisation do not enter;
* the planned pose of the box while it lies still (approach and retreat parts): where the
  plan last put it down (the held box at the end of the latest place part before the part),
  else its start pose in the scenario.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from bus_schemas import PlanPart
from components.controller.delay import StampedConfiguration, configuration_at
from components.controller.edge_targets import BoxFlipTargets, gripper_side, held_frame_name
from components.robot_model import RobotModel
from components.trajectory import Trajectory

FloatArray = npt.NDArray[np.float64]


class RobotSide:
    """Frame poses from the robot model (read-only; one scratch `Data`).

    Args:
        robot: The controller's robot model.
        camera_frame: The camera's optical frame in the model.
    """

    def __init__(self, robot: RobotModel, camera_frame: str) -> None:
        self.robot = robot
        self._data = robot.model.createData()
        self._camera_id = robot.frame_id(camera_frame)
        # (trajectory, part index) -> the box's planned pose: a cache of a pure function
        self._placed: dict[int, tuple[Trajectory, tuple[PlanPart, ...], FloatArray]] = {}

    def T_cam_frame_at(
        self, history: Sequence[StampedConfiguration], stamp_ns: int, frame: str
    ) -> FloatArray:
        """Pose of `frame` in the camera (4x4) at the configuration of time `stamp_ns`.

        The history's own entry at that time when there is one (an image is taken on a tick),
        else the interpolation of `configuration_at`.
        """
        q = next((np.array(h.q) for h in history if h.stamp_ns == stamp_ns), None)
        if q is None:
            q = configuration_at(self.robot.model, history, stamp_ns)
        if q is None:
            raise ValueError("no configuration history")
        model, data = self.robot.model, self._data
        pin.forwardKinematics(model, data, q)
        frame_id = self.robot.frame_id(frame)
        T_cam = pin.updateFramePlacement(model, data, self._camera_id)
        T_frame = pin.updateFramePlacement(model, data, frame_id)
        return np.asarray(T_cam.actInv(T_frame).homogeneous, dtype=np.float64)

    def placed_object_pose(
        self,
        targets: BoxFlipTargets,
        parts: tuple[PlanPart, ...],
        trajectory: Trajectory,
        part_index: int,
    ) -> FloatArray:
        """The box's planned world pose while it lies still during part `part_index`, 4x4."""
        cached = self._placed.get(part_index)
        if cached is not None and cached[0] is trajectory and cached[1] is parts:
            return cached[2]
        T = targets.T_world_box_start
        placed = [i for i in range(min(part_index, len(parts))) if parts[i].kind == "place"]
        if placed:
            part = parts[placed[-1]]
            handle = part.handle.removeprefix(f"{targets.box.name}/")
            frame = held_frame_name(targets.box.name, handle, gripper_side(part.gripper))
            q = trajectory.evaluate(self.robot.model, part.t_end_s).q
            model, data = self.robot.model, self._data
            pin.forwardKinematics(model, data, q)
            T = np.asarray(
                pin.updateFramePlacement(model, data, self.robot.frame_id(frame)).homogeneous,
                dtype=np.float64,
            )
        T.flags.writeable = False
        self._placed[part_index] = (trajectory, parts, T)
        return T
