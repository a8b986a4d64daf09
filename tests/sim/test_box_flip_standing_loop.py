"""Talos standing under the controller in the real simulator (both in-process, lockstep).

The plan holds the home posture; the simulator's encoder offsets make the measured posture
differ from the true one, so the controller's soles + CoM level is what keeps the robot where
it stands. No camera (render off): vision reports "nothing seen" every camera period.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from bus_schemas import Header, HumanoidTruth, ObjectPoses, Plan, PlanPart, SegmentActivation
from components.controller.component import ControllerComponent
from components.controller.component_config import ControllerComponentConfig
from components.runtime import InputBuffer
from components.runtime.stepping import Stepper
from components.trajectory import Trajectory, trajectory_to_msg
from sim.component import SimComponent, SimConfig

pytestmark = pytest.mark.sim
BOX_FLIP = str(Path(__file__).resolve().parents[2] / "scenarios" / "box_flip.toml")
TICK = 5_000_000
SECONDS = 2.0


def _hold_plan(controller: ControllerComponent) -> Plan:
    robot = controller.robot
    q = robot.compose_q([0, 0, 0, 0, 0, 0, 1], controller.scenario.robot.home)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    q[2] -= data.oMf[robot.frame_id("left_sole_link")].translation[2]  # soles on the floor
    trajectory = Trajectory(np.array([0.0, 10.0]), np.stack([q, q]), np.zeros((2, robot.model.nv)))
    msg = trajectory_to_msg(trajectory, robot.spec.actuated_joints)
    parts = (PlanPart(0.0, 10.0, "hold", "transit"),)
    return Plan(header=Header(0, 0, "planner"), request_id=1, trajectory=msg, parts=parts)


def test_talos_stands_under_the_controller_with_encoder_offsets() -> None:
    sim = SimComponent(SimConfig(scenario=BOX_FLIP, render=False))
    controller = ControllerComponent(ControllerComponentConfig(scenario=BOX_FLIP))
    try:
        steppers = {"sim": Stepper(sim), "controller": Stepper(controller)}
        buffers = {"sim": InputBuffer(sim.spec.inputs),
                   "controller": InputBuffer(controller.spec.inputs)}  # fmt: skip
        states = {"sim": sim.initial_state(7), "controller": controller.initial_state(7)}
        buffers["controller"].add("planner/plan", _hold_plan(controller))
        camera_period = controller.spec.inputs["vision/object_poses"].period_ns
        truths: list[HumanoidTruth] = []
        for k in range(int(SECONDS * 1e9 / TICK) + 1):
            now = k * TICK
            for name in ("sim", "controller"):
                if name == "controller":
                    fsm = SegmentActivation(Header(now, k, "fsm"), 0, "transit", now * 1e-9)
                    buffers[name].add("fsm/activation", fsm)
                    if now % camera_period == 0:  # nothing seen (no camera)
                        header = Header(now, now // camera_period, "vision")
                        buffers[name].add("vision/object_poses", ObjectPoses(header, "head", "f"))
                assert buffers[name].waiting_for(now) == [], (name, k)
                result = steppers[name].run(states[name], buffers[name].take(now), now)
                states[name] = result.state
                for topic, message in result.published:
                    for other, spec in (("sim", sim.spec), ("controller", controller.spec)):
                        if topic in spec.inputs:
                            buffers[other].add(topic, message)
                    if isinstance(message, HumanoidTruth):
                        truths.append(message)
    finally:
        sim.close()
    start, end = truths[0].root_pose.matrix(), truths[-1].root_pose.matrix()
    drift = float(np.linalg.norm(end[:3, 3] - start[:3, 3]))
    tilt = max(t.tilt_rad for t in truths)
    print(f"root drift {drift * 1e3:.2f} mm, max tilt {np.degrees(tilt):.3f} deg")
    assert drift < 5e-3 and tilt < np.radians(0.5)
