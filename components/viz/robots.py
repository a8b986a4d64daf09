"""The true robot (ground truth) and the believed robot (odometry + encoders), side by side.

Both are decimated to `SinkOptions.robot_hz` on simulation time. The true robot also poses
the held tool, the head camera and the executed tool-tip path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import rerun as rr

from bus_schemas import GroundTruth, JointState, Pose2D
from components.robot_model import RobotModel
from components.viz.columns import ColumnBuffer
from components.viz.options import SinkOptions
from components.viz.robot_visuals import RobotPoser, load_visual_parts, log_robot_meshes

TRUE_ROOT = "world/robot"
BELIEVED_ROOT = "world/robot_believed"
EXECUTED_PATH = "plan/tool_tip/executed"
BELIEVED_TINT = (255, 150, 40, 110)  # orange, semi-transparent


@dataclass(frozen=True, eq=False)
class RobotFrames:
    """Frames of the robot model the viewer follows ("" when the scenario has none).

    Attributes:
        tip: The tool-tip frame (its path is drawn).
        camera: The head camera's optical frame.
        holder: The frame the tool is held in.
        tool: The tool's object name.
        T_holder_tool: Nominal pose of the tool in the holder frame, 4x4 (None: no tool).
    """

    tip: str = ""
    camera: str = ""
    holder: str = ""
    tool: str = ""
    T_holder_tool: npt.NDArray[np.float64] | None = None


class RobotLog:
    """Poses both robots from their messages, and the things the true robot carries."""

    def __init__(
        self,
        stream: rr.RecordingStream,
        columns: ColumnBuffer,
        robot: RobotModel,
        options: SinkOptions,
        frames: RobotFrames,
    ) -> None:
        self.stream, self.columns, self.robot, self.options = stream, columns, robot, options
        self.frames = frames
        self.true = RobotPoser(robot)
        self.believed = RobotPoser(robot)
        self.T_world_camera: npt.NDArray[np.float64] | None = None
        self._bucket = {"true": -1, "believed": -1}
        self._names: dict[tuple[str, ...], list[int]] = {}
        self._path: list[npt.NDArray[np.float64]] = []
        self._path_bucket = -1
        self._path_dirty = False
        parts = load_visual_parts(robot)
        log_robot_meshes(stream, TRUE_ROOT, parts)
        if options.believed_robot:
            log_robot_meshes(stream, BELIEVED_ROOT, parts, BELIEVED_TINT)

    def _due(self, which: str, stamp_ns: int) -> bool:
        bucket = stamp_ns // self.options.robot_period_ns
        if bucket == self._bucket[which]:
            return False
        self._bucket[which] = bucket
        return True

    def _log_bodies(self, poser: RobotPoser, root: str, stamp_ns: int) -> None:
        for body, T in poser.body_poses():
            self.columns.transform(f"{root}/{body}", stamp_ns, T)

    def joint_state(self, msg: JointState, start: Pose2D) -> None:
        """The believed robot: encoders in the message's joint order, odometry base."""
        if not self.options.believed_robot or not self._due("believed", msg.header.stamp_ns):
            return
        index = self._names.get(msg.names)
        if index is None:
            index = [msg.names.index(j) for j in self.robot.spec.actuated_joints]
            self._names[msg.names] = index
        base = msg.base_odometry or start
        joints = np.asarray(msg.positions_rad)[index]
        self.believed.set_configuration(
            self.robot.compose_q((base.x_m, base.y_m, base.yaw_rad), joints)
        )
        self._log_bodies(self.believed, BELIEVED_ROOT, msg.header.stamp_ns)

    def ground_truth(self, msg: GroundTruth) -> None:
        """The true robot, the camera's and the tool's true poses and the tip's path."""
        stamp = msg.header.stamp_ns
        if not self._due("true", stamp):
            return
        b = msg.base_pose
        q = self.robot.compose_q((b.x_m, b.y_m, b.yaw_rad), msg.joint_positions_rad)
        self.true.set_configuration(q)
        self._log_bodies(self.true, TRUE_ROOT, stamp)
        frames = self.frames
        if frames.camera:
            self.T_world_camera = self.true.frame_pose(frames.camera)
        truth = {o.name: o.pose.matrix() for o in msg.objects if o.frame == "world"}
        if frames.tool in truth:
            self.columns.transform(f"world/objects/{frames.tool}", stamp, truth[frames.tool])
        elif frames.tool and frames.T_holder_tool is not None:
            T = self.true.frame_pose(frames.holder) @ frames.T_holder_tool
            self.columns.transform(f"world/objects/{frames.tool}", stamp, T)
        tip = truth.get(frames.tip) if frames.tip else None
        if tip is None and frames.tip:
            tip = self.true.frame_pose(frames.tip)
        if tip is not None:
            self._add_tip(stamp, tip[:3, 3])

    def _add_tip(self, stamp_ns: int, p: npt.NDArray[np.float64]) -> None:
        self.stream.log(f"world/objects/{self.frames.tip}", rr.Points3D([p], radii=[0.004],
                        colors=[(255, 40, 40, 255)]))  # fmt: skip
        if not self._path or np.linalg.norm(p - self._path[-1]) >= self.options.path_min_step_m:
            self._path.append(p)
            self._path_dirty = True
        bucket = stamp_ns // self.options.path_period_ns
        if bucket != self._path_bucket:
            self._path_bucket = bucket
            self.log_path()

    def log_path(self) -> None:
        """Log the executed tool-tip path so far (at the current time), if it grew."""
        if self._path_dirty and len(self._path) >= 2:
            strip = np.array(self._path)
            self.stream.log(EXECUTED_PATH, rr.LineStrips3D([strip], colors=[(230, 30, 30, 255)],
                            radii=[0.0015]))  # fmt: skip
            self._path_dirty = False
