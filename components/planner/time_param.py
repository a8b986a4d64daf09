"""Time parameterisation within velocity and acceleration limits, as trajectory knots."""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin


class Knots(NamedTuple):
    """Knots of a trajectory piece: times (k,) from 0, q (k, nq), v (k, nv)."""

    times_s: npt.NDArray[np.float64]
    q: npt.NDArray[np.float64]
    v: npt.NDArray[np.float64]


def _trapezoid(
    speed: float, accel: float, length: float
) -> tuple[list[float], list[float], list[float]]:
    """Times, arc lengths and speeds at the phase boundaries of a rest-to-rest profile."""
    if speed * speed / accel >= length:  # triangle
        t_a = float(np.sqrt(length / accel))
        return [0.0, t_a, 2 * t_a], [0.0, length / 2, length], [0.0, accel * t_a, 0.0]
    t_a = speed / accel
    s_a = 0.5 * speed * t_a
    t_c = (length - 2 * s_a) / speed
    return (
        [0.0, t_a, t_a + t_c, 2 * t_a + t_c],
        [0.0, s_a, length - s_a, length],
        [0.0, speed, speed, 0.0],
    )


def rest_to_rest(
    model: pin.Model,
    waypoints: npt.NDArray[np.float64],
    v_max: npt.NDArray[np.float64],
    a_max: npt.NDArray[np.float64],
) -> Knots:
    """Each straight piece between waypoints on a trapezoidal profile, stopping at waypoints.

    Pieces are geodesics of the model (`pin.interpolate`): straight in the joints, a
    constant body twist for the planar base. The knots reproduce the profile exactly.

    Args:
        model: Kinematic model.
        waypoints: (n, nq) configurations, n >= 1.
        v_max: (nv,) velocity limits (rad/s, m/s).
        a_max: (nv,) acceleration limits (rad/s², m/s²).
    """
    times, qs, vs = [0.0], [waypoints[0]], [np.zeros(model.nv)]
    for q0, q1 in itertools.pairwise(waypoints):
        delta = pin.difference(model, q0, q1)
        moving = np.abs(delta) > 1e-12
        if not moving.any():
            continue
        speed = float(np.min(v_max[moving] / np.abs(delta[moving])))
        accel = float(np.min(a_max[moving] / np.abs(delta[moving])))
        t, s, sd = _trapezoid(speed, accel, 1.0)
        start = times[-1]
        for tk, sk, sdk in zip(t[1:], s[1:], sd[1:], strict=True):
            times.append(start + tk)
            qs.append(q1.copy() if sk == 1.0 else pin.integrate(model, q0, sk * delta))
            vs.append(sdk * delta)
    return Knots(np.array(times), np.array(qs), np.array(vs))


def along_dense_path(
    qs: npt.NDArray[np.float64],
    tangents: npt.NDArray[np.float64],
    s_m: npt.NDArray[np.float64],
    speed_m_s: float,
    accel_m_s2: float,
    v_max: npt.NDArray[np.float64],
) -> Knots:
    """One rest-to-rest profile along a smooth, densely sampled path s -> q(s).

    Args:
        qs: (n, nq) samples of the path.
        tangents: (n, nv) dq/ds at the samples (per metre of s).
        s_m: (n,) increasing path parameter at the samples, from 0, in metres.
        speed_m_s: Largest ds/dt, lowered further to respect `v_max` at every sample.
        accel_m_s2: Largest d²s/dt².
        v_max: (nv,) velocity limits.
    """
    rates = np.max(np.abs(tangents) / v_max, axis=1)
    speed = min(speed_m_s, 1.0 / float(np.max(rates))) if np.max(rates) > 0 else speed_m_s
    length = float(s_m[-1])
    t, s, _ = _trapezoid(speed, accel_m_s2, length)
    times = np.array([_time_at(sk, t, s, speed, accel_m_s2, length) for sk in s_m])
    sdot = np.array([_speed_at(tk, t, speed, accel_m_s2) for tk in times])
    return Knots(times, qs.copy(), sdot[:, None] * tangents)


def _time_at(
    s: float, t: list[float], b: list[float], speed: float, accel: float, length: float
) -> float:
    if s <= b[1]:
        return float(np.sqrt(2 * s / accel))
    if len(t) == 4 and s <= b[2]:
        return t[1] + (s - b[1]) / speed
    return t[-1] - float(np.sqrt(max(0.0, 2 * (length - s) / accel)))


def _speed_at(time: float, t: list[float], speed: float, accel: float) -> float:
    peak = accel * t[1]
    if time <= t[1]:
        return accel * time
    if len(t) == 4 and time <= t[2]:
        return speed
    return max(0.0, min(peak, accel * (t[-1] - time)))
