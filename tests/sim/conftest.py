"""Shared fixtures of the simulator tests: the scenario, and helpers to drive the arm by IK."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pinocchio as pin
import pytest

from components.scenario import Faults, Scenario, load_scenario
from sim.base import PlanarPose

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "deburring.toml"
PRE_DRILL_BASE = PlanarPose(1.221, 0.233, 0.0)  # the base pose of the pre_drill posture


@pytest.fixture(scope="session")
def scenario() -> Scenario:
    return load_scenario(SCENARIO)


@pytest.fixture(scope="session")
def nominal(scenario: Scenario) -> Scenario:
    """The scenario with every fault disabled."""
    return dataclasses.replace(scenario, faults=Faults())


def tip_ik(world, T_world_target: np.ndarray, q_joints: npt.ArrayLike) -> np.ndarray:
    """Arm + torso joints putting the model's tool tip at a target (base fixed)."""
    rm = world.robot_model
    m, d = rm.model, rm.model.createData()
    tip = rm.frame_id(world.scenario.tool.tip_frame)
    base = world.true_base_pose()
    q = rm.compose_q([base.x_m, base.y_m, base.yaw_rad], q_joints)
    target = pin.SE3(T_world_target[:3, :3], T_world_target[:3, 3])
    cols = list(rm.actuated_v_index[:8])
    for _ in range(600):
        pin.framesForwardKinematics(m, d, q)
        err = pin.log6(d.oMf[tip].actInv(target)).vector
        if np.linalg.norm(err) < 1e-9:
            break
        J = pin.computeFrameJacobian(m, d, q, tip, pin.LOCAL)[:, cols]
        dq = np.zeros(m.nv)
        dq[cols] = J.T @ np.linalg.solve(J @ J.T + 1e-8 * np.eye(6), err)
        q = pin.integrate(m, q, 0.5 * dq)
        q[4:] = np.clip(q[4:], m.lowerPositionLimit[4:] + 1e-3, m.upperPositionLimit[4:] - 1e-3)
    return rm.split_q(q)[1]


def tip_velocity_command(world, twist_world: np.ndarray) -> np.ndarray:
    """Joint velocities (spec order) giving a world-aligned tip twist (v, ω) at the tip."""
    rm = world.robot_model
    m, d = rm.model, rm.model.createData()
    tip = rm.frame_id(world.scenario.tool.tip_frame)
    base = world.true_base_pose()
    q = rm.compose_q([base.x_m, base.y_m, base.yaw_rad], world.robot.joint_positions())
    pin.computeJointJacobians(m, d, q)
    pin.framesForwardKinematics(m, d, q)
    cols = list(rm.actuated_v_index[:8])
    J = pin.getFrameJacobian(m, d, tip, pin.LOCAL_WORLD_ALIGNED)[:, cols]
    command = np.zeros(len(rm.spec.actuated_joints))
    command[:8] = J.T @ np.linalg.solve(J @ J.T + 1e-8 * np.eye(6), twist_world)
    return command
