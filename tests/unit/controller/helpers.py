"""Shared builders for the controller tests: robots, random configurations, finite differences."""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.robot_model import (
    ExtraFrame,
    RobotModel,
    RobotSpec,
    build_robot_model,
    description_file,
    tiago_spec,
)

FloatArray = npt.NDArray[np.float64]

TALOS_URDF = "talos_data/robots/talos_reduced.urdf"


def translation_x(d_m: float) -> tuple[tuple[float, ...], ...]:
    T = np.eye(4)
    T[0, 3] = d_m
    return tuple(tuple(r) for r in T)


@functools.cache
def tiago() -> RobotModel:
    """Tiago with a drill tip 0.15 m along the tool link's x axis, and a camera-side frame."""
    return build_robot_model(
        tiago_spec(extra_frames=(ExtraFrame("drill_tip", "arm_tool_link", translation_x(0.15)),))
    )


@functools.cache
def talos() -> RobotModel:
    """Talos (reduced) on a free-flyer root, every joint actuated."""
    names = pin.buildModelFromUrdf(str(description_file(TALOS_URDF))).names[1:]
    return build_robot_model(
        RobotSpec(name="talos", urdf=TALOS_URDF, base="free_flyer", actuated_joints=tuple(names))
    )


def random_configuration(robot: RobotModel, rng: np.random.Generator) -> FloatArray:
    """Random q inside the joint limits (root pose within a few metres)."""
    model = robot.model
    lo = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -2.0)
    hi = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, 2.0)
    lo, hi = np.maximum(lo, -1e3), np.minimum(hi, 1e3)
    q = lo + rng.random(model.nq) * (hi - lo)
    if robot.spec.base == "planar":
        yaw = rng.uniform(-np.pi, np.pi)
        q[2:4] = np.cos(yaw), np.sin(yaw)
    elif robot.spec.base == "free_flyer":
        quat = rng.standard_normal(4)
        q[3:7] = quat / np.linalg.norm(quat)
    return q


def random_velocity(robot: RobotModel, rng: np.random.Generator, scale: float = 0.3) -> FloatArray:
    return scale * rng.standard_normal(robot.model.nv)


def finite_difference(
    f: Callable[[FloatArray], FloatArray], robot: RobotModel, q: FloatArray, h: float = 1e-6
) -> FloatArray:
    """Central differences of f along each velocity direction (q moved with pin.integrate)."""
    nv = robot.model.nv
    columns = []
    for i in range(nv):
        dv = np.zeros(nv)
        dv[i] = h
        plus = f(pin.integrate(robot.model, q, dv))
        minus = f(pin.integrate(robot.model, q, -dv))
        columns.append((plus - minus) / (2.0 * h))
    return np.stack(columns, axis=1)


def homogeneous(T: pin.SE3) -> FloatArray:
    return np.asarray(T.homogeneous, dtype=np.float64)
