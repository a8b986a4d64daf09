"""The base task's closed-form SE(2) terms against 50-digit finite differences.

The float finite-difference test of every task (test_task_jacobians) checks the Jacobian to
~1e-6; this one checks error, Jacobian and feed-forward to 1e-13 at headings from 0 to ~π,
on both sides of the switch to the series of `planar_log_terms`.
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext

import numpy as np
import pytest

from components.controller.tasks import BaseTrajectoryTask, Reference
from components.controller.tasks.base_trajectory_task import _SERIES_BELOW_RAD

D = Decimal
EPS = D(10) ** -50
STEP = D(10) ** -22  # central differences: truncation ~STEP², far below the checked 1e-13


def _sin_cos(x: Decimal) -> tuple[Decimal, Decimal]:
    term, s, k = x, x, 1
    while abs(term) > EPS:
        term = -term * x * x / ((2 * k) * (2 * k + 1))
        s, k = s + term, k + 1
    term, c, k = D(1), D(1), 1
    while abs(term) > EPS:
        term = -term * x * x / ((2 * k - 1) * (2 * k))
        c, k = c + term, k + 1
    return s, c


def _log(pose: tuple[Decimal, ...], pose_ref: tuple[Decimal, ...]) -> tuple[Decimal, ...]:
    """(ρ, θ) = log(T⁻¹ T*) of planar poses (x, y, cos, sin), in Decimal."""
    x, y, c, s = pose
    x_ref, y_ref, c_ref, s_ref = pose_ref
    t1 = c * (x_ref - x) + s * (y_ref - y)
    t2 = c * (y_ref - y) - s * (x_ref - x)
    cos_m, sin_m = c * c_ref + s * s_ref, c * s_ref - s * c_ref
    theta = D(math.atan2(float(sin_m), float(cos_m)))
    for _ in range(4):  # Newton on sin θ cos_m − cos θ sin_m = 0
        sn, cs = _sin_cos(theta)
        theta -= (sn * cos_m - cs * sin_m) / (cs * cos_m + sn * sin_m)
    h = theta / 2
    sn, cs = _sin_cos(h)
    a = D(1) if theta == 0 else h * cs / sn
    return a * t1 + h * t2, a * t2 - h * t1, theta


def _moved(pose: tuple[Decimal, ...], twist: tuple[Decimal, ...]) -> tuple[Decimal, ...]:
    """pose · exp(twist) to first order (exact enough for a 1e-22 step)."""
    x, y, c, s = pose
    v1, v2, w = twist
    sw, cw = _sin_cos(w)
    return x + c * v1 - s * v2, y + s * v1 + c * v2, c * cw - s * sw, s * cw + c * sw


def _reference_terms(q: np.ndarray, q_ref: np.ndarray, v_ref: np.ndarray):
    pose, pose_ref = tuple(map(D, q[:4])), tuple(map(D, q_ref[:4]))
    error = _log(pose, pose_ref)
    jacobian = np.zeros((3, 3))
    for j in range(3):
        twist = tuple(STEP if i == j else D(0) for i in range(3))
        plus = _log(_moved(pose, twist), pose_ref)
        minus = _log(_moved(pose, tuple(-t for t in twist)), pose_ref)
        jacobian[:, j] = [float((p - m) / (2 * STEP)) for p, m in zip(plus, minus, strict=True)]
    twist = tuple(D(float(v)) * STEP for v in v_ref[:3])
    plus = _log(pose, _moved(pose_ref, twist))
    minus = _log(pose, _moved(pose_ref, tuple(-t for t in twist)))
    rate = [float((p - m) / (2 * STEP)) for p, m in zip(plus, minus, strict=True)]
    return np.array([float(e) for e in error]), jacobian, np.array(rate)


@pytest.mark.parametrize(
    "dtheta",
    [0.0, 1e-9, 1e-5, 0.01, 0.99 * _SERIES_BELOW_RAD, 1.01 * _SERIES_BELOW_RAD, 0.5, 2.0, 3.1],
)
def test_terms_match_high_precision_finite_differences(tiago_robot, rng, dtheta) -> None:
    robot = tiago_robot
    task = BaseTrajectoryTask(robot, gain=0.0, lateral_gain=0.0)
    for _ in range(2):
        yaw = rng.uniform(-np.pi, np.pi)
        q = robot.compose_q([*rng.uniform(-2.0, 2.0, 2), yaw], np.zeros(10))
        q_ref = robot.compose_q([*rng.uniform(-2.0, 2.0, 2), yaw + dtheta], np.zeros(10))
        v_ref = rng.standard_normal(robot.model.nv)
        with localcontext() as context:
            context.prec = 60
            error, jacobian, rate = _reference_terms(q, q_ref, v_ref)
        terms = task.compute_terms(robot, q, Reference(q_ref, v_ref))
        np.testing.assert_allclose(terms.error, error, rtol=0, atol=1e-13)
        np.testing.assert_allclose(terms.jacobian[:, :3], jacobian, rtol=0, atol=1e-13)
        np.testing.assert_array_equal(terms.jacobian[:, 3:], 0.0)
        np.testing.assert_allclose(-terms.desired_rate, rate, rtol=0, atol=1e-13)
