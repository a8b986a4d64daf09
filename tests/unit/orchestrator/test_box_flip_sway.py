"""The box flip's sway figure: a rocking CoM shows, a planned quasi-static motion does not."""

from __future__ import annotations

import numpy as np

from orchestrator.box_flip_evaluation import max_sway

TICK_S = 0.005
WINDOW = 101  # half a second of ticks


def _times(seconds: float) -> np.ndarray:
    return np.arange(round(seconds / TICK_S)) * TICK_S


def test_a_two_hertz_rocking_of_two_millimetres_is_measured_as_about_two() -> None:
    t = _times(6.0)
    com = np.stack([0.002 * np.sin(2 * np.pi * 2.0 * t), np.zeros_like(t)], axis=1)
    assert 0.0019 < max_sway(com, WINDOW) < 0.0021


def test_a_quasi_static_shift_of_the_com_is_not_sway() -> None:
    """The half turn moves the CoM a few centimetres in seconds: far under a millimetre."""
    t = _times(8.0)
    shift = 0.03 * (0.5 - 0.5 * np.cos(np.pi * t / 4.0))  # 3 cm in 4 s, smooth
    com = np.stack([shift, 0.5 * shift], axis=1)
    assert max_sway(com, WINDOW) < 2e-4


def test_a_growing_oscillation_reports_its_largest_swing() -> None:
    t = _times(6.0)
    amplitude = 0.001 * np.exp(0.5 * t)  # the instability seen before the gains were lowered
    com = np.stack(
        [amplitude * np.cos(2 * np.pi * 2.2 * t), amplitude * np.sin(2 * np.pi * 2.2 * t)], 1
    )
    assert max_sway(com, WINDOW) > 0.015


def test_too_short_a_record_has_no_sway_figure() -> None:
    assert np.isnan(max_sway(np.zeros((50, 2)), WINDOW))
