"""Fault sampling (once per seed) and the per-frame image faults.

Every value is drawn from numpy Generators seeded from (run seed, "sim"); all draws happen
whatever is enabled, in a fixed order, so enabling one fault never changes another's value.
Per-frame draws (noise, drops) use a generator keyed by the frame index, so a frame's
faults do not depend on how many frames came before or which were rendered.
"""

from __future__ import annotations

import functools
import math
import zlib
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from components.scenario import Scenario, TagOcclusion
from components.scenario.geometry import matrix_tuple

SIM_STREAM = zlib.crc32(b"sim")
OCCLUSION_GREY = 128


def rng_for(seed: int, *keys: int) -> np.random.Generator:
    """The simulator's generator for (seed, "sim", *keys)."""
    return np.random.default_rng([seed, SIM_STREAM, *keys])


@dataclass(frozen=True)
class FaultSample:
    """The faults of one run, drawn from its seed.

    Attributes:
        base_offset: (dx_m, dy_m, dyaw_rad) added to the true base pose by the odometry.
        T_tool_offset: Offset composed on the nominal tool pose: true = nominal @ offset, 4x4.
        encoder_offsets: Added to each joint reading (spec order, rad or m).
        reported_intrinsics: (fx, fy, cx, cy) the camera reports, OpenCV convention, px.
    """

    base_offset: tuple[float, float, float]
    T_tool_offset: tuple[tuple[float, ...], ...]
    encoder_offsets: tuple[float, ...]
    reported_intrinsics: tuple[float, float, float, float]


def _rotation(axis: npt.NDArray[np.float64], angle_rad: float) -> npt.NDArray[np.float64]:
    k = axis / np.linalg.norm(axis)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle_rad) * K + (1.0 - math.cos(angle_rad)) * (K @ K)


def _unit(rng: np.random.Generator, n: int) -> npt.NDArray[np.float64]:
    v = rng.normal(size=n)
    return v / np.linalg.norm(v)


def sample_faults(
    scenario: Scenario, seed: int, joint_is_prismatic: tuple[bool, ...]
) -> FaultSample:
    """Draw the faults of the run `seed`.

    Args:
        scenario: The scenario (fault ranges and nominal camera).
        seed: The run seed.
        joint_is_prismatic: For each actuated joint (spec order), whether it is prismatic.
    """
    f = scenario.faults
    rng = rng_for(seed)
    radius = f.base_localisation.radius_m * math.sqrt(rng.uniform())
    heading = rng.uniform(-math.pi, math.pi)
    dyaw = math.radians(f.base_localisation.yaw_deg) * rng.uniform(-1.0, 1.0)
    base = (radius * math.cos(heading), radius * math.sin(heading), dyaw)
    t = _unit(rng, 3) * f.tool_offset.translation_m * rng.uniform() ** (1.0 / 3.0)
    R = _rotation(_unit(rng, 3), math.radians(f.tool_offset.rotation_deg) * rng.uniform())
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    u = rng.uniform(-1.0, 1.0, size=len(joint_is_prismatic))
    scale = [1e-3 if p else math.radians(1.0) for p in joint_is_prismatic]
    enc = tuple(float(x) * f.encoder_offsets.max_deg * s for x, s in zip(u, scale, strict=True))
    focal = 1.0 + f.camera_intrinsics.focal_rel * rng.uniform(-1.0, 1.0)
    dc = f.camera_intrinsics.principal_px * rng.uniform(-1.0, 1.0, size=2)
    fx, fy, cx, cy = scenario.camera.intrinsics()
    intrinsics = (fx * focal, fy * focal, cx + float(dc[0]), cy + float(dc[1]))
    return FaultSample(
        base_offset=base if f.base_localisation.enabled else (0.0, 0.0, 0.0),
        T_tool_offset=matrix_tuple(T if f.tool_offset.enabled else np.eye(4)),
        encoder_offsets=enc if f.encoder_offsets.enabled else (0.0,) * len(enc),
        reported_intrinsics=intrinsics if f.camera_intrinsics.enabled else (fx, fy, cx, cy),
    )


def active_occlusions(scenario: Scenario, t_s: float) -> list[TagOcclusion]:
    """The occlusions whose time window contains `t_s` (seconds of simulation time)."""
    return [o for o in scenario.faults.tag_occlusions if o.t_start_s <= t_s < o.t_end_s]


def frame_dropped(scenario: Scenario, seed: int, frame_index: int) -> bool:
    """Whether camera frame `frame_index` is lost."""
    drop = scenario.faults.dropped_frames
    p = rng_for(seed, 1, frame_index).uniform()
    return drop.enabled and p < drop.probability


def apply_image_faults(
    image: npt.NDArray[np.uint8],
    scenario: Scenario,
    seed: int,
    frame_index: int,
    regions_px: list[tuple[float, float, float, float]],
) -> npt.NDArray[np.uint8]:
    """Paint occluded regions grey, then add the image noise.

    Args:
        image: (h, w, 3) uint8 rendered image (not modified).
        scenario: The scenario (noise settings).
        seed: The run seed.
        frame_index: Index of the frame (keys its noise).
        regions_px: (u_min, v_min, u_max, v_max) rectangles to hide, pixels.
    """
    out = image.copy()
    h, w = out.shape[:2]
    for u0, v0, u1, v1 in regions_px:
        c0, r0 = max(0, math.floor(u0)), max(0, math.floor(v0))
        c1, r1 = min(w, math.ceil(u1) + 1), min(h, math.ceil(v1) + 1)
        if c1 > c0 and r1 > r0:
            out[r0:r1, c0:c1] = OCCLUSION_GREY
    noise = scenario.faults.image_noise
    if noise.enabled and noise.sigma > 0.0:
        draws = rng_for(seed, 2, frame_index).integers(0, 1 << 16, out.shape, dtype=np.uint16)
        # int16: room below 0. Indices converted to intp first: `take` with uint16 ones
        # converts them element by element, at twice the cost of the lookup itself.
        noisy = rounded_gaussian_table(noise.sigma).take(draws.astype(np.intp))
        noisy += out
        out = np.clip(noisy, 0, 255, out=noisy).astype(np.uint8)
    return out


@functools.cache
def rounded_gaussian_table(sigma: float) -> npt.NDArray[np.int16]:
    """Inverse CDF of round(N(0, σ²)) on 2¹⁶ equally likely 16-bit draws.

    A pixel of integer value x with Gaussian noise, rounded to an integer, is x + round(n):
    so the noise is drawn as integers. A table lookup on 16-bit draws costs ~4 ms a 640×480
    frame, where drawing float64 normals and rounding them took ~25 ms. The table is
    symmetric (its mean is exactly 0); it gives each integer k its probability to within
    2⁻¹⁶ and cuts the tails at ≈ 4.3 σ.
    """
    half = np.arange(1 << 15)
    u = (half + 0.5) / (1 << 16)  # the lower half of the draws, mirrored for the upper
    k_max = math.ceil(10.0 * sigma) + 1
    ks = np.arange(-k_max, 1)
    cdf = np.array([0.5 * math.erfc(-(k + 0.5) / (sigma * math.sqrt(2.0))) for k in ks])
    lower = ks[np.searchsorted(cdf, u)]  # smallest k with P(round(n) <= k) >= u
    return np.concatenate((lower, -lower[::-1])).astype(np.int16)


@dataclass(frozen=True)
class BoxFlipFaultSample:
    """The box-flip faults of one run, drawn from its seed (their own stream: drawing them
    changes none of `sample_faults`' values).

    Attributes:
        surface_offset: (dx_m, dy_m, dyaw_rad): the table stands at its nominal position +
            (dx, dy, 0), turned by dyaw about the vertical through its centre.
        T_slip: Offset of the box in the gripper at grasp time, in the handle frame:
            held handle = handle at closing @ T_slip, 4x4.
        drift_direction: Unit direction of the slow slide while held, handle frame, (3,).
    """

    surface_offset: tuple[float, float, float]
    T_slip: tuple[tuple[float, ...], ...]
    drift_direction: tuple[float, float, float]


def sample_box_flip_faults(scenario: Scenario, seed: int) -> BoxFlipFaultSample:
    """Draw the table-pose and slip faults of the run `seed` (all drawn whatever is enabled).

    Table: offset uniform in a disc of `surface_pose.translation_m`, yaw uniform in
    ±`yaw_deg`. Slip: translation uniform in a ball of `object_slip.translation_m`, rotation
    about a uniform axis by an angle uniform in ±`rotation_deg`.
    """
    f = scenario.faults
    rng = rng_for(seed, 3)
    radius = f.surface_pose.translation_m * math.sqrt(rng.uniform())
    heading = rng.uniform(-math.pi, math.pi)
    dyaw = math.radians(f.surface_pose.yaw_deg) * rng.uniform(-1.0, 1.0)
    surface = (radius * math.cos(heading), radius * math.sin(heading), dyaw)
    slip = f.object_slip
    t = _unit(rng, 3) * slip.translation_m * rng.uniform() ** (1.0 / 3.0)
    R = _rotation(_unit(rng, 3), math.radians(slip.rotation_deg) * rng.uniform(-1.0, 1.0))
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    drift = _unit(rng, 3)
    return BoxFlipFaultSample(
        surface_offset=surface if f.surface_pose.enabled else (0.0, 0.0, 0.0),
        T_slip=matrix_tuple(T if slip.enabled else np.eye(4)),
        drift_direction=(float(drift[0]), float(drift[1]), float(drift[2])),
    )
