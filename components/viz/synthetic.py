"""A synthetic run recording with realistic traffic, for the viewer's tests and benchmark.

Not a simulation: the robot follows a made-up three-part plan exactly (the truth), the
believed robot is the truth plus a base offset and encoder offsets, the errors decay
exponentially, images are a moving gradient; vision measures the part in every image and
the drill in four out of five, `VISION_OFFSET_M` off along the camera's x axis. Ground-truth
objects are named as the simulator names them (``drill_tip``, ``drill``, ``part``,
``hole:<name>``, ``camera:head``). Every message is a real bus message, written
with the recorder's own writer.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from bus_schemas import (
    CameraImage,
    CameraIntrinsics,
    Event,
    Fault,
    FsmState,
    GroundTruth,
    Header,
    JointState,
    Message,
    NamedPose,
    ObjectPose,
    ObjectPoses,
    Plan,
    PlanPart,
    PlanRequest,
    Pose,
    Pose2D,
    TagDetection,
    TagDetections,
    TaskError,
    TaskErrors,
    encode,
    from_numpy,
)
from components.recorder.mcap_writer import RecordingWriter
from components.robot_model import RobotModel, build_robot_model
from components.scenario import Scenario, load_scenario
from components.trajectory import Trajectory, trajectory_to_msg
from components.viz.robot_visuals import RobotPoser

BASE_OFFSET = (0.03, -0.02, 0.02)  # believed - true: m, m, rad
ENCODER_OFFSET_RAD = 0.002
VISION_OFFSET_M = 0.002  # measured - true, along the camera's x axis
SERVO_TASK = "gripper_in_handle"
KINDS = ("transit", "transit", "approach")


@dataclass(frozen=True)
class SyntheticRun:
    """Attributes: duration_s; joint_hz (joint state, truth, errors, FSM); image_hz; image
    width_px and height_px."""

    duration_s: float = 2.0
    joint_hz: float = 200.0
    image_hz: float = 10.0
    width_px: int = 64
    height_px: int = 48


def make_plan_trajectory(robot: RobotModel, scenario: Scenario, duration_s: float) -> Trajectory:
    """Drive to the part with the arm folded, unfold to pre-drill, then creep forward."""
    home, drill = scenario.robot.home, scenario.robot.posture("pre_drill")
    start = scenario.robot.base_start.as_tuple()
    q = np.stack([
        robot.compose_q(start, home),
        robot.compose_q((1.2, 0.233, 0.0), home),
        robot.compose_q((1.221, 0.233, 0.0), drill),
        robot.compose_q((1.26, 0.233, 0.0), drill),
    ])  # fmt: skip
    times = np.array([0.0, 1 / 3, 2 / 3, 1.0]) * duration_s
    return Trajectory(times, q, np.zeros((4, robot.model.nv)))


def _image(run: SyntheticRun, k: int) -> npt.NDArray[np.uint8]:
    x = np.linspace(0, 255, run.width_px, dtype=np.float64)
    y = np.linspace(0, 255, run.height_px, dtype=np.float64)
    img = np.empty((run.height_px, run.width_px, 3), dtype=np.uint8)
    img[..., 0] = (x[None, :] + 4 * k) % 256
    img[..., 1] = y[:, None]
    img[..., 2] = 128
    return img


class _Writer:
    """Numbers headers per topic and writes encoded messages."""

    def __init__(self, writer: RecordingWriter) -> None:
        self.writer = writer
        self.seq: Counter[str] = Counter()

    def header(self, topic: str, stamp_ns: int) -> Header:
        seq = self.seq[topic]
        self.seq[topic] += 1
        return Header(stamp_ns=stamp_ns, seq=seq, source=topic.split("/")[0])

    def put(self, topic: str, message: Message) -> None:
        self.writer.write(topic, encode(message), message.header.stamp_ns)


def _state_messages(
    w: _Writer, robot: RobotModel, poser: RobotPoser, scenario: Scenario,
    q: npt.NDArray[np.float64], t_ns: int,
) -> None:  # fmt: skip
    (x, y, yaw), joints = robot.split_q(q)
    poser.set_configuration(q)
    part = scenario.part
    named = {
        scenario.tool.tip_frame: poser.frame_pose(scenario.tool.tip_frame),
        scenario.tool.name: poser.frame_pose(scenario.tool.name),
        part.name: part.pose.matrix(),
        **{f"hole:{h.name}": part.T_world_hole(h.name) for h in part.holes},
        "camera:head": poser.frame_pose(scenario.camera.frame),
    }
    w.put("sim/ground_truth", GroundTruth(
        header=w.header("sim/ground_truth", t_ns), base_pose=Pose2D(x, y, yaw),
        joint_positions_rad=tuple(joints.tolist()),
        objects=tuple(NamedPose(n, "world", Pose.from_matrix(T)) for n, T in named.items()),
    ))  # fmt: skip
    dx, dy, dyaw = BASE_OFFSET
    w.put("sim/joint_state", JointState(
        header=w.header("sim/joint_state", t_ns), names=robot.spec.actuated_joints,
        positions_rad=tuple((joints + ENCODER_OFFSET_RAD).tolist()),
        velocities_rad_s=(0.0,) * len(joints), base_odometry=Pose2D(x + dx, y + dy, yaw + dyaw),
    ))  # fmt: skip


def _control_messages(w: _Writer, part: int, part_t_s: float, t_ns: int, last: int) -> None:
    decay = float(np.exp(-2.0 * part_t_s))
    tasks = [TaskError("base", 0, (0.01 * decay,), 0.01 * decay)]
    if KINDS[part] == "approach":
        e = (0.02 * decay, 0.0, 0.0, 0.03 * decay, 0.0, 0.0)
        tasks.append(TaskError(SERVO_TASK, 1, e, 0.02 * decay, 0.03 * decay, True))
    tasks.append(TaskError("posture", len(tasks), (0.05 * decay,), 0.05 * decay))
    w.put("controller/task_errors", TaskErrors(w.header("controller/task_errors", t_ns), part,
                                               tuple(tasks)))  # fmt: skip
    transition = f"part:{last} -> part:{part}" if part != last else ""
    w.put("fsm/state", FsmState(w.header("fsm/state", t_ns), f"part:{part}", part, transition,
                                "converged" if transition else ""))  # fmt: skip
    if transition:
        w.put("controller/event", Event(w.header("controller/event", t_ns), "part_started",
                                        f"part {part}", {"part": float(part)}))  # fmt: skip


def _object_poses(
    w: _Writer, poser: RobotPoser, scenario: Scenario, k: int, t_ns: int
) -> None:  # after the truth of the same tick, as in a real run
    T_world_camera = poser.frame_pose(scenario.camera.frame)
    seen = {scenario.part.name: scenario.part.pose.matrix()}
    if k % 5:
        seen[scenario.tool.name] = poser.frame_pose(scenario.tool.name)
    objects = []
    for name, T_world_object in seen.items():
        T = np.linalg.inv(T_world_camera) @ T_world_object
        T[0, 3] += VISION_OFFSET_M
        objects.append(ObjectPose(name, Pose.from_matrix(T), 0.1, 2))
    w.put("vision/object_poses", ObjectPoses(w.header("vision/object_poses", t_ns), "head",
                                             scenario.camera.frame, tuple(objects)))  # fmt: skip


def _camera_messages(w: _Writer, run: SyntheticRun, scenario: Scenario, k: int, t_ns: int) -> None:
    fx, fy, cx, cy = scenario.camera.intrinsics()
    sx, sy = run.width_px / scenario.camera.width_px, run.height_px / scenario.camera.height_px
    w.put("sim/image", CameraImage(
        header=w.header("sim/image", t_ns), camera="head", frame=scenario.camera.frame,
        encoding="rgb8", width_px=run.width_px, height_px=run.height_px,
        intrinsics=CameraIntrinsics(fx * sx, fy * sy, cx * sx, cy * sy),
        pixels=from_numpy(_image(run, k)),
    ))  # fmt: skip
    u = 10.0 + k % 20
    corners = ((u, 10.0), (u + 8, 10.0), (u + 8, 18.0), (u, 18.0))
    dets = (TagDetection(0, corners, 50.0), TagDetection(1, tuple((a + 20, b) for a, b in corners)))
    w.put("vision/tag_detections", TagDetections(w.header("vision/tag_detections", t_ns), "head",
                                                 dets if k % 5 else ()))  # fmt: skip


def _plan_messages(
    w: _Writer, robot: RobotModel, scenario: Scenario, path: Path, run: SyntheticRun
) -> Trajectory:
    traj = make_plan_trajectory(robot, scenario, run.duration_s)
    w.put("fsm/plan_request", PlanRequest(w.header("fsm/plan_request", 0), 0, path.read_text(), 0))
    edges = [PlanPart(float(traj.times_s[i]), float(traj.times_s[i + 1]), f"e{i}", KINDS[i])
             for i in range(3)]  # fmt: skip
    msg = trajectory_to_msg(traj, robot.spec.actuated_joints)
    w.put("planner/plan", Plan(w.header("planner/plan", 0), 0, msg, tuple(edges)))
    return traj


def write_synthetic_recording(scenario_path: Path, out: Path, run: SyntheticRun) -> Counter[str]:
    """Write a synthetic recording of `run` to `out`; returns the message count per topic."""
    scenario = load_scenario(scenario_path)
    robot = build_robot_model(scenario.robot_spec())
    poser = RobotPoser(robot)
    writer = RecordingWriter(out, metadata={"run_id": "synthetic", "seed": "0"})
    w = _Writer(writer)
    traj = _plan_messages(w, robot, scenario, scenario_path, run)
    period_ns = round(1e9 / run.joint_hz)
    image_every = round(run.joint_hz / run.image_hz)
    last_part = 0
    n_ticks = round(run.duration_s * run.joint_hz) + 1
    for k in range(n_ticks):
        t_ns = k * period_ns
        t_s = t_ns * 1e-9
        part = min(2, int(np.searchsorted(traj.times_s, t_s, side="right")) - 1)
        _state_messages(w, robot, poser, scenario, traj.evaluate(robot.model, t_s).q, t_ns)
        _control_messages(w, part, t_s - float(traj.times_s[part]), t_ns, last_part)
        last_part = part
        if k % image_every == 0:
            _camera_messages(w, run, scenario, k // image_every, t_ns)
            _object_poses(w, poser, scenario, k // image_every, t_ns)
        if k == n_ticks // 2:
            w.put("sim/fault", Fault(w.header("sim/fault", t_ns), "sim", "dropped_frame", "",
                                     "synthetic fault"))  # fmt: skip
    writer.close()
    return w.seq
