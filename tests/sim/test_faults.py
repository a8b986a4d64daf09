"""Each fault changes exactly what it names, by the configured amount, seeded by the run seed."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

from components.scenario import (
    BaseLocalisationFault,
    CameraIntrinsicsFault,
    DroppedFramesFault,
    EncoderOffsetFault,
    Faults,
    ImageNoiseFault,
    Scenario,
    TagOcclusion,
    ToolOffsetFault,
)
from sim.faults import apply_image_faults, frame_dropped, rounded_gaussian_table, sample_faults

pytestmark = pytest.mark.sim
PRISMATIC = (True,) + (False,) * 9


def _with(scenario: Scenario, **faults: Any) -> Scenario:
    return dataclasses.replace(scenario, faults=Faults(**faults))


def test_nominal_scenario_has_no_offsets(nominal: Scenario) -> None:
    s = sample_faults(nominal, 3, PRISMATIC)
    assert s.base_offset == (0.0, 0.0, 0.0) and set(s.encoder_offsets) == {0.0}
    np.testing.assert_array_equal(np.array(s.T_tool_offset), np.eye(4))
    assert s.reported_intrinsics == nominal.camera.intrinsics()


def test_base_localisation_error_within_range_and_alone(nominal: Scenario) -> None:
    s = _with(nominal, base_localisation=BaseLocalisationFault(True, 0.05, 3.0))
    for seed in range(50):
        f = sample_faults(s, seed, PRISMATIC)
        assert math.hypot(f.base_offset[0], f.base_offset[1]) <= 0.05
        assert abs(f.base_offset[2]) <= math.radians(3.0)
        assert set(f.encoder_offsets) == {0.0} and f.reported_intrinsics == s.camera.intrinsics()
    radii = [math.hypot(*sample_faults(s, k, PRISMATIC).base_offset[:2]) for k in range(200)]
    assert max(radii) > 0.045  # fills the disc


def test_tool_offset_within_range(nominal: Scenario) -> None:
    s = _with(nominal, tool_offset=ToolOffsetFault(True, 0.01, 3.0))
    for seed in range(50):
        T = np.array(sample_faults(s, seed, PRISMATIC).T_tool_offset)
        angle = math.acos(np.clip((np.trace(T[:3, :3]) - 1) / 2, -1, 1))
        assert np.linalg.norm(T[:3, 3]) <= 0.01 and angle <= math.radians(3.0) + 1e-12
        assert sample_faults(s, seed, PRISMATIC).base_offset == (0.0, 0.0, 0.0)


def test_encoder_offsets_within_range(nominal: Scenario) -> None:
    s = _with(nominal, encoder_offsets=EncoderOffsetFault(True, 0.2))
    offsets = np.array(sample_faults(s, 1, PRISMATIC).encoder_offsets)
    assert np.all(np.abs(offsets[1:]) <= math.radians(0.2)) and abs(offsets[0]) <= 0.2e-3
    assert np.all(offsets != 0.0)


def test_camera_intrinsics_error_changes_reported_only(nominal: Scenario) -> None:
    s = _with(nominal, camera_intrinsics=CameraIntrinsicsFault(True, 0.01, 2.0))
    fx, fy, cx, cy = sample_faults(s, 2, PRISMATIC).reported_intrinsics
    fx0, fy0, cx0, cy0 = s.camera.intrinsics()
    assert fx != fx0 and abs(fx / fx0 - 1) <= 0.01 and fx / fx0 == pytest.approx(fy / fy0)
    assert 0 < abs(cx - cx0) <= 2.0 and 0 < abs(cy - cy0) <= 2.0


def test_enabling_one_fault_keeps_the_others(scenario: Scenario) -> None:
    a = sample_faults(scenario, 5, PRISMATIC)
    b = sample_faults(
        dataclasses.replace(
            scenario, faults=dataclasses.replace(scenario.faults, tool_offset=ToolOffsetFault())
        ),
        5,
        PRISMATIC,
    )
    assert a.base_offset == b.base_offset and a.encoder_offsets == b.encoder_offsets
    assert a.T_tool_offset != b.T_tool_offset


def test_image_noise_has_configured_sigma(nominal: Scenario) -> None:
    image = np.full((240, 320, 3), 128, np.uint8)
    s = _with(nominal, image_noise=ImageNoiseFault(True, 2.0))
    noisy = apply_image_faults(image, s, 0, 4, [])
    assert np.std(noisy.astype(float) - 128) == pytest.approx(2.0, rel=0.05)
    np.testing.assert_array_equal(noisy, apply_image_faults(image, s, 0, 4, []))
    assert not np.array_equal(noisy, apply_image_faults(image, s, 0, 5, []))
    np.testing.assert_array_equal(apply_image_faults(image, nominal, 0, 4, []), image)


def test_occlusion_region_painted(nominal: Scenario) -> None:
    image = np.zeros((240, 320, 3), np.uint8)
    out = apply_image_faults(image, nominal, 0, 0, [(10.0, 20.0, 29.0, 39.0)])
    assert np.all(out[20:40, 10:30] == 128) and out.sum() == 20 * 20 * 3 * 128


def test_dropped_frames_rate(nominal: Scenario) -> None:
    s = _with(nominal, dropped_frames=DroppedFramesFault(True, 0.2))
    drops = [frame_dropped(s, 0, k) for k in range(2000)]
    assert np.mean(drops) == pytest.approx(0.2, abs=0.03)
    assert not any(frame_dropped(nominal, 0, k) for k in range(100))


def test_tag_occlusion_window_in_world(nominal: Scenario) -> None:
    from sim.faults import active_occlusions

    s = _with(nominal, tag_occlusions=(TagOcclusion(None, 0, 1.0, 2.0),))
    assert active_occlusions(s, 0.5) == [] and len(active_occlusions(s, 1.5)) == 1
    assert active_occlusions(s, 2.0) == []


@pytest.mark.parametrize("sigma", [0.5, 2.0, 7.0])
def test_image_noise_is_the_rounded_gaussian_of_sigma(sigma: float) -> None:
    table = rounded_gaussian_table(sigma)
    assert table.shape == (1 << 16,) and int(table.sum()) == 0  # symmetric: no bias
    for k in range(-3, 4):
        exact = 0.5 * (
            math.erfc(-(k + 0.5) / (sigma * math.sqrt(2)))
            - math.erfc(-(k - 0.5) / (sigma * math.sqrt(2)))
        )
        assert np.mean(table == k) == pytest.approx(exact, abs=2.0 / (1 << 16))
