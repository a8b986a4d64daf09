"""Delay compensation of a vision measurement, and the configuration history it needs.

A relative pose T_target_frame measured in an image taken at t_img reaches the controller
later. Write the true relative pose as T_true(q) = L · T_model(q) · R, where L is the
world-side error (base localisation, part placement: large, several cm) and R the tool-side
error (tool in hand: smaller), both constant over the delay. Then

    T_true(now) = T_true(img) · R⁻¹ · T_model(q_img)⁻¹ · T_model(q_now) · R
                ≈ T_meas(img) · T_model(q_img)⁻¹ · T_model(q_now),

exact whatever L when R = I, and otherwise off by the conjugation of the small motion
T_model(q_img)⁻¹ T_model(q_now) by R (second order). The motion since the image is the
frame's motion in its own coordinates, which encoders and odometry increments give well;
the other order (T_model(now) T_model(img)⁻¹ T_meas(img)) would instead be exact for R = I
only if L = I, i.e. it would carry the large base error into the propagation.
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class StampedConfiguration:
    """A measured configuration q at simulation time `stamp_ns`."""

    stamp_ns: int
    q: tuple[float, ...]


def compensate_delay(
    T_measured_image: pin.SE3, T_model_image: pin.SE3, T_model_now: pin.SE3
) -> pin.SE3:
    """Propagate a relative pose measured at image time to now (see the module docstring).

    Args:
        T_measured_image: T_target_frame measured in the image at t_img.
        T_model_image: The model's T_target_frame(q_img).
        T_model_now: The model's T_target_frame(q_now).

    Returns:
        T_meas(img) · T_model(img)⁻¹ · T_model(now).
    """
    return T_measured_image * T_model_image.actInv(T_model_now)


def push_configuration(
    history: tuple[StampedConfiguration, ...],
    stamp_ns: int,
    q: FloatArray,
    keep_ns: int,
) -> tuple[StampedConfiguration, ...]:
    """History with (stamp_ns, q) appended and entries older than `keep_ns` dropped.

    Entries at or after `stamp_ns` are replaced (time went back: a new run or a replay). The
    newest entry older than the horizon is kept, so that any time inside the horizon lies
    between two entries.
    """
    if history and history[-1].stamp_ns >= stamp_ns:
        # the history is sorted by stamp: drop from the end (usually one entry, pushed again
        # at the same time by the component and then by the task controller)
        end = len(history) - 1
        while end > 0 and history[end - 1].stamp_ns >= stamp_ns:
            end -= 1
        history = history[:end]
    cut = stamp_ns - keep_ns
    first = 0
    while first + 1 < len(history) and history[first + 1].stamp_ns <= cut:
        first += 1
    return (*history[first:], StampedConfiguration(stamp_ns, tuple(q.tolist())))


def configuration_at(
    model: pin.Model, history: Sequence[StampedConfiguration], stamp_ns: int
) -> FloatArray | None:
    """q at `stamp_ns`, interpolated on the configuration manifold between history entries.

    Args:
        model: Robot model (for the interpolation).
        history: Configurations sorted by stamp, oldest first (as `push_configuration`
            keeps them).
        stamp_ns: Time of the configuration wanted.

    Returns:
        The configuration, the oldest one if `stamp_ns` is older than the history, the newest
        one if it is newer; None for an empty history.
    """
    if not history:
        return None
    if stamp_ns <= history[0].stamp_ns:
        return np.array(history[0].q)
    # the first entry at or after stamp_ns (history is sorted, as push_configuration keeps
    # it): the pair before it is the first pair that brackets stamp_ns
    index = bisect.bisect_left(history, stamp_ns, key=_stamp)
    if index == len(history):
        return np.array(history[-1].q)
    before, after = history[index - 1], history[index]
    span = after.stamp_ns - before.stamp_ns
    alpha = 0.0 if span == 0 else (stamp_ns - before.stamp_ns) / span
    return np.asarray(
        pin.interpolate(model, np.array(before.q), np.array(after.q), alpha), dtype=np.float64
    )


def _stamp(entry: StampedConfiguration) -> int:
    return entry.stamp_ns
