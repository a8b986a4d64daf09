"""`RerunSink`: bus messages in, Rerun logs out, on the simulation-time timeline.

The same sink serves a live run (the ``viz`` component) and a recording (`from_recording`).
It is the one place with side effects on purpose: it writes to a Rerun recording stream.
Everything is logged at the message's ``header.stamp_ns`` on the ``sim_time`` timeline (no
wall-clock timeline: the SDK's ``log_time``/``log_tick`` are switched off); scene context
(meshes, objects, obstacles) is logged once, statically, at construction.

Entity tree::

    world/robot/<body>[/<geometry>]     true robot (ground truth), meshes static
    world/robot_believed/...            believed robot (odometry + encoders), tinted
    world/objects/<name>[/...]          part (plate, holes, tags), drill, obstacles, tool tip
    world/camera/<camera>[/image|/tags] pinhole, images, detected tag outlines
    world/measured/<object>[/shape]     vision's measured poses (through the true camera)
    vision/<object>/{position_m,angle_rad}  vision's error against the truth
    plan/tool_tip/{planned,executed}    tool-tip paths; plan/base/planned
    errors/<task>/level_<l>/{linear_m,angular_rad}
    fsm/state, fsm/part_index
    log/<component>/{event,fault}
"""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Callable
from typing import cast

import numpy as np
import rerun as rr

from bus_schemas import (
    CameraImage,
    Event,
    Fault,
    FsmState,
    GroundTruth,
    JointState,
    Message,
    ObjectPoses,
    Plan,
    PlanFailed,
    Pose2D,
    SampledFaults,
    TagDetections,
    TaskErrors,
)
from components.robot_model import RobotModel, build_robot_model, tiago_spec
from components.scenario import Scenario
from components.viz import camera, plan_path, scene, status
from components.viz.blueprint import default_blueprint
from components.viz.columns import TIMELINE, ColumnBuffer
from components.viz.measured import MeasuredLog
from components.viz.options import SinkOptions
from components.viz.robots import BELIEVED_ROOT, RobotFrames, RobotLog
from components.viz.truth import TruthHistory, camera_object

log = logging.getLogger(__name__)


def _frames(robot: RobotModel, scenario: Scenario | None) -> RobotFrames:
    camera_frame = (
        robot.spec.camera_frame if robot.model.existFrame(robot.spec.camera_frame) else ""
    )
    if scenario is None:
        return RobotFrames(camera=camera_frame)
    tool = scenario.tool
    return RobotFrames(
        tip=tool.tip_frame,
        camera=camera_frame,
        holder=tool.holder_frame,
        tool=tool.name,
        T_holder_tool=tool.pose_in_holder.matrix(),
    )


class RerunSink:
    """Turns bus messages into Rerun logs (see the module docstring for the entity tree)."""

    def __init__(
        self,
        stream: rr.RecordingStream,
        scenario: Scenario | None,
        options: SinkOptions | None = None,
        robot: RobotModel | None = None,
    ) -> None:
        """Log the static scene and the robot meshes (loaded once).

        Args:
            stream: Where to log (saving to a file, a spawned viewer, or a gRPC server).
            scenario: The run's scenario (objects, tool frames); None draws the robot only.
            options: What to log and how much.
            robot: A prebuilt model of `scenario.robot_spec()` (built if None).
        """
        self.stream = stream
        self.options = options or SinkOptions()
        self.scenario = scenario
        stream.set_log_time_enabled(False)
        stream.set_log_tick_enabled(False)
        spec = scenario.robot_spec() if scenario is not None else tiago_spec()
        self.robot = robot or build_robot_model(spec)
        self.columns = ColumnBuffer(stream, self.options.batch_rows)
        self.frames = _frames(self.robot, scenario)
        self.robots = RobotLog(stream, self.columns, self.robot, self.options, self.frames)
        self.cameras = camera.CameraLog(self.options)
        self.fsm = status.FsmLog(self.options.robot_period_ns)
        self.errors = status.TaskErrorLog()
        self.truth = TruthHistory()
        self.measured = MeasuredLog(stream, self.columns, scenario)
        self.counts: Counter[str] = Counter()
        self.tasks: dict[str, bool] = {}
        self._start = Pose2D(0.0, 0.0, 0.0)
        self._stamp_ns: int | None = None
        self._part_pose: tuple[float, ...] = ()
        if scenario is not None:
            self._log_scenario(scenario)
        # each topic carries the schema that bus_schemas.topics names for it
        self._handlers: dict[str, Callable[[str, Message], None]] = {
            "sim/joint_state": lambda t, m: self.robots.joint_state(
                cast(JointState, m), self._start
            ),
            "sim/ground_truth": lambda t, m: self._ground_truth(cast(GroundTruth, m)),
            "sim/image": lambda t, m: self._image(cast(CameraImage, m)),
            "sim/faults": lambda t, m: status.log_sampled_faults(stream, cast(SampledFaults, m)),
            "vision/tag_detections": lambda t, m: camera.log_tag_detections(
                stream, cast(TagDetections, m)
            ),
            "vision/object_poses": lambda t, m: self.measured.object_poses(
                cast(ObjectPoses, m), self.truth
            ),
            "planner/plan": lambda t, m: self._plan(cast("Plan | PlanFailed", m)),
            "controller/task_errors": lambda t, m: self._task_errors(cast(TaskErrors, m)),
            "fsm/state": lambda t, m: self.fsm.handle(stream, self.columns, cast(FsmState, m)),
        }

    def _log_scenario(self, scenario: Scenario) -> None:
        start = scenario.robot.base_start
        self._start = Pose2D(start.x_m, start.y_m, start.yaw_rad)
        scene.log_static_scene(self.stream, scenario)
        self._at(0)
        self._log_part(scenario.part.pose.matrix())
        if self.options.believed_robot:
            holder = self.robot.model.frames[self.robot.frame_id(scenario.tool.holder_frame)]
            body = self.robots.believed.bodies[holder.parentJoint]
            T_joint_tool = holder.placement.homogeneous @ scenario.tool.pose_in_holder.matrix()
            root = f"{BELIEVED_ROOT}/{body}/{scenario.tool.name}"
            self.stream.log(root, rr.Transform3D(translation=T_joint_tool[:3, 3],
                            mat3x3=T_joint_tool[:3, :3]), static=True)  # fmt: skip
            scene.log_tool(self.stream, scenario.tool, root)

    def _at(self, stamp_ns: int) -> None:
        if stamp_ns != self._stamp_ns:  # most messages of a tick share its stamp
            self.stream.set_time(TIMELINE, duration=np.timedelta64(stamp_ns, "ns"))
            self._stamp_ns = stamp_ns

    def shows(self, topic: str) -> bool:
        """Whether messages of `topic` are drawn (the others are ignored by `handle`)."""
        return topic in self._handlers or topic.endswith(("/event", "/fault"))

    def handle(self, topic: str, message: Message) -> None:
        """Log one message of `topic` (topics the viewer does not show are ignored)."""
        handler = self._handlers.get(topic)
        if handler is not None:
            self._at(message.header.stamp_ns)
            handler(topic, message)
        elif isinstance(message, Event):
            self._at(message.header.stamp_ns)
            status.log_event(self.stream, topic.split("/", 1)[0], message)
        elif isinstance(message, Fault):
            self._at(message.header.stamp_ns)
            status.log_fault(self.stream, topic.split("/", 1)[0], message)
        else:
            return
        self.counts[topic] += 1

    def _ground_truth(self, msg: GroundTruth) -> None:
        self.truth.add(msg)
        self.robots.ground_truth(msg)
        if self.scenario is not None:
            T = self.truth.pose(self.scenario.part.name, msg.header.stamp_ns)
            if T is not None:
                self._log_part(T)

    def _log_part(self, T: np.ndarray) -> None:
        """The part's pose (nominal, then true), logged only when it changes."""
        key = tuple(np.round(T[:3].ravel(), 9))
        if self.scenario is None or key == self._part_pose:
            return
        self._part_pose = key
        self.stream.log(f"{scene.OBJECTS}/{self.scenario.part.name}",
                        rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]))  # fmt: skip

    def _task_errors(self, msg: TaskErrors) -> None:
        self.errors.handle(self.columns, msg)
        new = {t.name: t.measured for t in msg.tasks if t.name not in self.tasks}
        if new:  # one error plot per task: the layout grows with the tasks seen
            self.tasks.update(new)
            self.stream.send_blueprint(default_blueprint(tasks=sorted(self.tasks.items())))

    def _image(self, msg: CameraImage) -> None:
        T = self.truth.pose(camera_object(msg.camera), msg.header.stamp_ns)
        if T is None:
            T = self.robots.T_world_camera
        if T is not None:
            self.columns.transform(camera.camera_entity(msg.camera), msg.header.stamp_ns, T)
        self.cameras.image(self.stream, msg)

    def _plan(self, msg: Plan | PlanFailed) -> None:
        if isinstance(msg, PlanFailed):
            status.log_plan_failed(self.stream, msg)
            return
        if not self.frames.tip:
            return
        try:
            plan_path.log_plan(self.stream, msg, self.robot, self.frames.tip,
                               self.options.plan_dt_s)  # fmt: skip
        except (plan_path.PlanError, ValueError, RuntimeError) as exc:
            self.stream.log("log/viz/event", rr.TextLog(f"plan not drawn: {exc}", level="WARN"))

    def flush(self) -> None:
        """Send everything buffered (the executed path so far, the column buffers)."""
        self.robots.log_path()
        self.columns.flush()
        self.stream.flush()
