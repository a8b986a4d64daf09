"""Controller tick benchmark: Tiago, three levels (base trajectory, measured drill tip in a
hole, posture), kinematics and matrix building included.

Prints median and p99 tick times over N ticks x R runs for
  * the HQP with PIQP only where a bound is active (``auto``, the default),
  * the HQP with PIQP on every level (``piqp``),
  * a plain numpy pseudo-inverse null-space cascade of the same levels (no bounds),
and the ratios. Goal (issue): median <= 150 us, p99 <= 500 us. The three closed loops take
turns in blocks of 250 ticks, so that they share whatever else the machine is doing: on a
shared machine the absolute times move from run to run, the ratios much less.

Then the whole controller COMPONENT's `step` (deburring scenario, 200 Hz, on an approach part
of a hand-made plan, closed loop on the kinematic model, base odometry 5 cm off, a vision
result every 20 ticks): the step call itself with an already-decoded inbox (no bus, no codec):
plan evaluation, q from the joint state, the measured pose, the QP, limits, messages.

    python bench/controller.py [--ticks 2000] [--runs 5] [--skip-component] [--clock cpu]
    OPENBLAS_NUM_THREADS=2 python bench/controller.py   # to see what BLAS threads do
"""

from __future__ import annotations

import argparse
import os

# small matrices: BLAS threads only add hand-over latency (set before numpy loads BLAS)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import statistics
import time
from collections.abc import Callable
from typing import Literal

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
    Pose2D,
    SegmentActivation,
)
from components.controller import (
    ControllerConfig,
    HqpConfig,
    Measurement,
    PartFrames,
    Reference,
    RelativePoseTask,
    TaskController,
    build_controller,
)
from components.controller.component import ControllerComponent
from components.controller.component_config import ControllerComponentConfig
from components.robot_model import ExtraFrame, RobotModel, build_robot_model, tiago_spec
from components.trajectory import Trajectory, trajectory_to_msg

DT_NS = 2_000_000  # 500 Hz
CLOCKS = {"wall": time.perf_counter_ns, "cpu": time.thread_time_ns}  # --clock
FOLDED = np.array([0.15, 0.2, -1.34, -0.2, 1.94, -1.57, 1.1, 0.0, 0.0, -0.3])  # inside the limits
VISION_PERIOD, VISION_LATENCY = 15, 25  # ticks: 33 Hz camera, 50 ms late


def _robot() -> RobotModel:
    T = np.eye(4)
    T[0, 3] = 0.15
    tip = ExtraFrame("drill_tip", "arm_tool_link", tuple(tuple(r) for r in T))
    return build_robot_model(tiago_spec(extra_frames=(tip,)))


def _plan(robot: RobotModel, t_s: float) -> Reference:
    """A smooth, consistent plan: base on an arc (constant twist), arm joints sweeping."""
    v = np.zeros(robot.model.nv)
    v[0], v[2] = 0.05, 0.05
    q = pin.integrate(robot.model, robot.compose_q([0.0, 0.0, 0.0], FOLDED), v * t_s)
    phase = np.arange(8)
    scale = 0.1 * np.r_[0.1, np.ones(7)]
    v[3:11] = scale * np.cos(phase + t_s)
    q[4:12] += scale * (np.sin(phase + t_s) - np.sin(phase))
    return Reference(q, v)


class _Loop:
    """One closed loop of the benchmark: a controller (or the pinv cascade) driving its own q.

    The loops take turns (`_run_interleaved`), so that on a shared machine every variant sees
    the same load and the ratios printed are meaningful even when the absolute times are not.
    """

    def __init__(self, controller: TaskController, pinv: bool, clock: Callable[[], int]) -> None:
        self.controller, self.pinv, self.clock = controller, pinv, clock
        task = controller.levels[1][0]
        assert isinstance(task, RelativePoseTask)  # the measured drill tip in the hole
        self.task = task
        self.L = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, 0.05), np.array([0.04, -0.03, 0.0]))
        self.reset()

    def reset(self) -> None:
        robot = self.controller.robot
        self.q = pin.integrate(robot.model, _plan(robot, 0.0).q, np.full(robot.model.nv, 0.01))
        self.state, self.qs, self.k = self.controller.initial_state(), [], 0

    def tick(self) -> float:
        """One tick; returns the time of the controller call alone, in µs."""
        controller, robot, k = self.controller, self.controller.robot, self.k
        now_ns = k * DT_NS
        reference = _plan(robot, now_ns * 1e-9)
        self.qs.append(self.q)
        measurements = ()
        if k % VISION_PERIOD == 0 and k >= VISION_LATENCY:
            q_img = self.qs[k - VISION_LATENCY]
            T_seen = (self.L * self.task.compute_model_pose(robot, q_img)).homogeneous
            measurements = (Measurement(self.task.name, T_seen, (k - VISION_LATENCY) * DT_NS),)
        start = self.clock()
        if self.pinv:
            v = _pinv_tick(controller, self.q, reference)
        else:
            self.state, command = controller.compute_command(
                self.state, self.q, reference, measurements, now_ns
            )
            v = command.v
        elapsed = (self.clock() - start) * 1e-3
        self.q = pin.integrate(robot.model, self.q, v * DT_NS * 1e-9)
        self.k += 1
        return elapsed


def _run_interleaved(loops: list[_Loop], ticks: int, block: int = 250) -> list[list[float]]:
    """Tick times of each loop; the loops take turns, `block` ticks at a time.

    Blocks long enough that a loop's code and data stay warm in the caches as when it runs
    alone (only the first tick of a block is cold), short enough (~0.1 s) that every loop
    sees the same load.
    """
    for loop in loops:
        loop.reset()
    times: list[list[float]] = [[] for _ in loops]
    for start in range(0, ticks, block):
        for loop, loop_times in zip(loops, times, strict=True):
            loop_times += [loop.tick() for _ in range(min(block, ticks - start))]
    return times


def _pinv_tick(controller: TaskController, q: np.ndarray, reference: Reference) -> np.ndarray:
    """The same levels (model value for the measured task), numpy pinv null-space, no bounds."""
    levels, _ = controller.assemble_levels(q, reference)
    u = np.zeros(controller.space.nu)
    P = np.eye(controller.space.nu)
    for A, b in levels:
        AP_pinv = np.linalg.pinv(A @ P, rcond=1e-6)
        u = u + AP_pinv @ (b - A @ u)
        P = P - AP_pinv @ (A @ P)
    return controller.space.to_velocity(u)


SCENARIO = "scenarios/deburring.toml"
BASE = (1.221, 0.233, 0.0)  # the scenario's pre_drill posture faces hole h4 from here


def _component_plan(c: ControllerComponent) -> Plan:
    """10 s on the pre_drill posture with the arm sweeping; one approach part to hole h4."""
    robot = c.robot
    times = np.linspace(0.0, 10.0, 41)
    arm = np.r_[0.0, np.ones(7), 0.0, 0.0] * 0.05
    joints = np.array(c.scenario.robot.posture("pre_drill")) + np.sin(times)[:, None] * arm
    q = np.stack([robot.compose_q(BASE, j) for j in joints])
    v = np.zeros((len(times), robot.model.nv))
    v[:, 3:] = np.cos(times)[:, None] * arm
    part = PlanPart(0.0, 10.0, "approach", "approach", "drill_tip", "part/h4", "part")
    return Plan(
        header=Header(0, 0, "planner"),
        request_id=1,
        parts=(part,),
        trajectory=trajectory_to_msg(Trajectory(times, q, v), robot.spec.actuated_joints),
    )


def _seen(c: ControllerComponent, q: np.ndarray, stamp_ns: int) -> ObjectPoses:
    data = c.robot.model.createData()
    pin.framesForwardKinematics(c.robot.model, data, q)
    T_cam_world = np.linalg.inv(
        data.oMf[c.robot.model.getFrameId(c.scenario.camera.frame)].homogeneous
    )
    T_world_tool = data.oMf[c.robot.model.getFrameId(c.scenario.tool.name)].homogeneous
    objects = tuple(
        ObjectPose(name, Pose.from_matrix(T_cam_world @ T), 0.1, 1)
        for name, T in (("part", c.scenario.part.pose.matrix()), ("drill", T_world_tool))
    )
    return ObjectPoses(Header(stamp_ns, 0, "vision"), "head", "optical", objects)


def _component_run(
    c: ControllerComponent, plan: Plan, ticks: int, clock: Callable[[], int]
) -> list[float]:
    """Closed loop: the true q integrates the command; the inbox is what the barrier gives."""
    robot, period = c.robot, c.spec.period_ns
    latency = c.config.vision_latency_ns
    q = c.robot.compose_q(BASE, c.scenario.robot.posture("pre_drill"))
    q = pin.integrate(robot.model, q, np.full(robot.model.nv, 0.01))
    state, times, qs = c.initial_state(0), [], {}
    for k in range(ticks):
        now = k * period
        qs[now] = q
        root, joints = robot.split_q(q)
        js = JointState(
            Header(now, k, "sim"),
            robot.spec.actuated_joints,
            tuple(joints.tolist()),
            (0.0,) * len(joints),
            Pose2D(root[0] + 0.05, root[1], root[2]),
        )
        inbox: list[Message] = [plan] if k == 0 else []
        inbox += [js, SegmentActivation(Header(now, k, "fsm"), 0, "approach", now * 1e-9)]
        image = now - latency
        if image >= 0 and image % c.scenario.camera.period_ns == 0:
            inbox.append(_seen(c, qs[image], image))
        start = clock()
        state, out = c.step(state, inbox, now)
        times.append((clock() - start) * 1e-3)
        command = out[0]
        assert isinstance(command, JointCommand)  # the step's first message
        u = np.array(command.velocities_rad_s)
        v = np.r_[command.base_linear_m_s, 0.0, command.base_angular_rad_s, u]
        q = pin.integrate(robot.model, q, v * period * 1e-9)
    return times


def _bench_component(ticks: int, runs: int, clock: Callable[[], int]) -> None:
    c = ControllerComponent(ControllerComponentConfig(scenario=SCENARIO))
    plan = _component_plan(c)
    _component_run(c, plan, 200, clock)  # warm-up
    samples = [t for _ in range(runs) for t in _component_run(c, plan, ticks, clock)]
    median, p99 = _stats(samples)
    period_us = c.spec.period_ns * 1e-3
    print(
        f"component step: median {median:7.1f} us   p99 {p99:7.1f} us   ({runs} runs x "
        f"{ticks} ticks at {1e6 / period_us:.0f} Hz: {100 * median / period_us:.1f} % of a tick)"
        f"   OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}"
    )


def _stats(samples: list[float]) -> tuple[float, float]:
    ordered = sorted(samples)
    return statistics.median(ordered), ordered[int(0.99 * (len(ordered) - 1))]


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--ticks", type=int, default=2000)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument(
        "--skip-component", action="store_true", help="only the task controller benchmark"
    )
    parser.add_argument(
        "--clock",
        choices=sorted(CLOCKS),
        default="wall",
        help="wall: elapsed time (the goal's measure); cpu: this thread's CPU time, which "
        "leaves out the time the thread waits for a core on a loaded machine",
    )
    args = parser.parse_args()
    clock = CLOCKS[args.clock]
    robot = _robot()
    hole = pin.SE3(pin.rpy.rpyToMatrix(0.0, np.pi / 2, 0.0), np.array([0.9, -0.3, 0.9]))
    frames = PartFrames(
        gripper_frame="drill_tip", T_world_handle=tuple(tuple(r) for r in hole.homogeneous)
    )
    levels = build_controller(robot, "approach", frames)
    variants: tuple[tuple[str, Literal["auto", "piqp"], bool], ...] = (
        ("hqp auto", "auto", False),
        ("hqp piqp", "piqp", False),
        ("pinv", "auto", True),
    )
    loops = [
        _Loop(
            TaskController(robot, levels, ControllerConfig(hqp=HqpConfig(solver=solver))),
            pinv,
            clock,
        )
        for _, solver, pinv in variants
    ]
    _run_interleaved(loops, 200)  # warm-up
    samples: list[list[float]] = [[] for _ in loops]
    for _ in range(args.runs):
        for all_times, times in zip(samples, _run_interleaved(loops, args.ticks), strict=True):
            all_times += times
    results = {}
    for (label, _, _), loop, times in zip(variants, loops, samples, strict=True):
        results[label] = _stats(times)
        median, p99 = results[label]
        print(
            f"{label:9s}: median {median:7.1f} us   p99 {p99:7.1f} us"
            f"   ({args.runs} runs x {args.ticks} ticks, nu = {loop.controller.space.nu},"
            f" {args.clock} clock)"
        )
    for label in ("hqp auto", "hqp piqp"):
        print(f"ratio {label} / pinv: median {results[label][0] / results['pinv'][0]:.2f}")
    median, p99 = results["hqp auto"]
    verdict = "met" if median <= 150.0 and p99 <= 500.0 else "NOT met"
    print(f"goal (median <= 150 us, p99 <= 500 us) for hqp auto: {verdict} ({args.clock} clock)")
    if args.skip_component:
        return
    _bench_component(args.ticks, args.runs, clock)


if __name__ == "__main__":
    main()
