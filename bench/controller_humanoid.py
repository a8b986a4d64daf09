"""Controller tick benchmark, Talos on the box flip (nv = 38): feet + CoM, the measured gripper
on the box handle, posture.

Closed loop on the kinematic model (left sole held by the floor: the root follows the legs),
an approach of the left gripper from the home posture, a perfect vision result every 20 ticks
(the box 1.5 cm / 2° off its nominal pose), 100 ms latency. Two figures, median and p99:

  * the TASK CONTROLLER tick (`TaskController.compute_command`: kinematics, task terms, HQP,
    bounds), which is the issue's goal: median <= 300 us, p99 <= 1 ms;
  * the whole controller COMPONENT `step` with an already-decoded inbox (plan evaluation, q
    from joint state and root estimate, support anchor, measured pose, the QP, messages).

    python bench/controller_humanoid.py [--ticks 700] [--runs 3] [--clock cpu|wall]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin

from bus_schemas import (
    Header,
    JointCommand,
    JointState,
    Message,
    ObjectPose,
    ObjectPoses,
    Plan,
    PlanPart,
    Pose,
    RootEstimate,
    SegmentActivation,
)
from components.controller.component import ControllerComponent
from components.controller.component_config import ControllerComponentConfig
from components.controller.task_controller import TaskController
from components.scenario.task import BoxFlipTask
from components.trajectory import Trajectory, trajectory_to_msg

SCENARIO = str(Path(__file__).resolve().parents[1] / "scenarios" / "box_flip.toml")
TICK = 5_000_000
FRAME = 100_000_000
LATENCY = 100_000_000
APPROACH_S = 2.0
PART = PlanPart(0.0, APPROACH_S, "approach", "approach", "left", "box/left", "box", "table")


def _home(c: ControllerComponent) -> np.ndarray:
    robot = c.robot
    q = robot.compose_q([0, 0, 0, 0, 0, 0, 1], c.scenario.robot.home)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    q[2] -= data.oMf[robot.frame_id("left_sole_link")].translation[2]
    return q


def _plan(c: ControllerComponent) -> Plan:
    q0 = _home(c)
    q1 = q0.copy()
    names = c.robot.spec.actuated_joints
    for name, delta in (("arm_left_1_joint", -0.3), ("arm_left_2_joint", 0.2),
                        ("arm_left_4_joint", -0.4)):  # fmt: skip
        q1[c.robot.actuated_q_index[names.index(name)]] += delta
    times = np.array([0.0, APPROACH_S, 10.0])
    trajectory = Trajectory(times, np.stack([q0, q1, q1]), np.zeros((3, c.robot.model.nv)))
    return Plan(Header(0, 0, "planner"), 1, trajectory_to_msg(trajectory, names), (PART,))


def _inputs(c: ControllerComponent, q: np.ndarray, now: int) -> list[Message]:
    root, joints = c.robot.split_q(q)
    names = c.robot.spec.actuated_joints
    return [
        JointState(Header(now, 0, "sim"), names, tuple(joints.tolist()), (0.0,) * len(names)),
        RootEstimate(Header(now, 0, "sim"), "base_link",
                     Pose(tuple(root[:3].tolist()), tuple(root[3:].tolist())),
                     (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
    ]  # fmt: skip


def _seen(
    c: ControllerComponent, q: np.ndarray, T_world_box: np.ndarray, stamp: int
) -> ObjectPoses:
    data = c.robot.model.createData()
    pin.framesForwardKinematics(c.robot.model, data, q)
    T_cam_world = np.linalg.inv(data.oMf[c.robot.frame_id(c.scenario.camera.frame)].homogeneous)
    seen = [("box", T_world_box)]  # and the grippers by their tags, where the kinematics say
    seen += [(t.link, data.oMf[c.robot.frame_id(t.link)].homogeneous)
             for t in c.scenario.robot.tagged_links]  # fmt: skip
    objects = tuple(ObjectPose(n, Pose.from_matrix(T_cam_world @ T), 0.1, 1) for n, T in seen)
    return ObjectPoses(Header(stamp, 0, "vision"), "head", "optical", objects)


class _Timed:
    """Wraps every TaskController's compute_command to time it (the library tick)."""

    def __init__(self, clock: Callable[[], int]) -> None:
        self.clock, self.samples = clock, []
        self._original = TaskController.compute_command

    def __enter__(self) -> _Timed:
        original, timed = self._original, self

        def compute_command(controller, *args, **kwargs):
            start = timed.clock()
            out = original(controller, *args, **kwargs)
            timed.samples.append((timed.clock() - start) * 1e-3)
            return out

        TaskController.compute_command = compute_command  # type: ignore[method-assign]
        return self

    def __exit__(self, *exc: object) -> None:
        TaskController.compute_command = self._original  # type: ignore[method-assign]


def _run(c: ControllerComponent, ticks: int, clock: Callable[[], int]) -> tuple[list, list]:
    """One closed-loop run: (library tick times, component step times), µs."""
    model = c.robot.model
    plan, q = _plan(c), _home(c)
    task = c.scenario.task
    assert isinstance(task, BoxFlipTask)  # the box-flip scenario
    T_box = task.box.pose.matrix()
    T_box[0, 3] += 0.015
    yaw = np.radians(2.0)
    T_box[:3, :3] = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0],
                              [0, 0, 1]]) @ T_box[:3, :3]  # fmt: skip
    state, qs, steps = c.initial_state(0), {}, []
    data = model.createData()
    sole = c.robot.frame_id("left_sole_link")
    with _Timed(clock) as timed:
        for k in range(ticks):
            now = k * TICK
            qs[now] = q
            t_plan = min(now * 1e-9, APPROACH_S)
            inbox: list[Message] = [plan] if k == 0 else []
            inbox += _inputs(c, q, now)
            rate = 1.0 if t_plan < APPROACH_S else 0.0
            inbox.append(
                SegmentActivation(Header(now, k, "fsm"), 0, "approach", t_plan, plan_rate=rate)
            )
            if now >= LATENCY and (now - LATENCY) % FRAME == 0:
                inbox.append(_seen(c, qs[now - LATENCY], T_box, now - LATENCY))
            start = clock()
            state, out = c.step(state, inbox, now)
            steps.append((clock() - start) * 1e-3)
            (command,) = [m for m in out if isinstance(m, JointCommand)]
            u = np.array(command.velocities_rad_s)
            J = pin.computeFrameJacobian(model, data, q, sole)
            v = np.r_[np.linalg.solve(J[:, :6], -J[:, 6:] @ u), u]
            q = pin.integrate(model, q, v * TICK * 1e-9)
    return timed.samples, steps


def _stats(samples: list[float]) -> tuple[float, float]:
    ordered = sorted(samples)
    return statistics.median(ordered), ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))]


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--ticks", type=int, default=700)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu")
    args = parser.parse_args()
    clock = time.thread_time_ns if args.clock == "cpu" else time.perf_counter_ns
    c = ControllerComponent(ControllerComponentConfig(scenario=SCENARIO))
    library, component = [], []
    for _ in range(args.runs):
        a, b = _run(c, args.ticks, clock)
        library += a[20:]  # the first ticks build the part's controller
        component += b[20:]
    print(f"Talos box flip, nv = {c.robot.model.nv}, {args.runs} x {args.ticks} ticks, "
          f"{args.clock} clock")  # fmt: skip
    for name, samples in (("task controller tick", library), ("component step", component)):
        median, p99 = _stats(samples)
        print(f"  {name:22s} median {median:7.1f} us   p99 {p99:7.1f} us")
    print("  goal (task controller tick): median <= 300 us, p99 <= 1000 us")


if __name__ == "__main__":
    main()
