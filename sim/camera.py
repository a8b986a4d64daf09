"""Cameras: the head RGB camera on the optical frame, and a free overview camera.

SAPIEN cameras look along their +x with z up; an optical frame looks along +z with y down:
`T_optical_sapien` maps one to the other. SAPIEN's principal point is half a pixel off
OpenCV's convention (OpenCV puts pixel centres at integers): cx_sapien = cx_opencv + 0.5.

With the minimal shader the pictures are 8-bit (``r8g8b8a8unorm`` for ``Color`` and
``ColorRaw``, 16-bit integers for ``PositionSegmentation``) instead of 32-bit floats: less
memory traffic in lavapipe and no float→uint8 conversion (measured in ``bench/sim.py``).
The minimal shader's G-buffer colour is already the final shaded colour, so the 8-bit
G-buffer loses nothing beyond the final 8-bit quantisation. Pitfall (SAPIEN 3.0.3):
``camera.get_picture_names()`` crashes the process; do not call it.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import sapien

from components.scenario import CameraSettings
from sim.poses import to_sapien

T_OPTICAL_SAPIEN = np.array(
    [[0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)


def set_camera_shader(name: str, eight_bit: bool = True) -> None:
    """Select the camera shader for cameras created afterwards (``minimal`` or ``default``).

    Args:
        name: Shader pack.
        eight_bit: With ``minimal``: 8-bit pictures (faster); the ``default`` shader keeps
            its float pictures.
    """
    sapien.render.set_camera_shader_dir(name)
    if name == "minimal":
        color = "r8g8b8a8unorm" if eight_bit else "r32g32b32a32sfloat"
        sapien.render.set_picture_format("Color", color)
        sapien.render.set_picture_format("ColorRaw", color)
        position = "r16g16b16a16sint" if eight_bit else "r32g32b32a32sint"
        sapien.render.set_picture_format("PositionSegmentation", position)


def _make_camera(
    width_px: int,
    height_px: int,
    intrinsics: tuple[float, float, float, float],
    near: float,
    far: float,
) -> sapien.render.RenderCameraComponent:
    fx, fy, cx, cy = intrinsics
    camera = sapien.render.RenderCameraComponent(width_px, height_px)
    camera.set_perspective_parameters(near, far, fx, fy, cx + 0.5, cy + 0.5, 0.0)
    return camera


def mount_head_camera(
    link: sapien.physx.PhysxArticulationLinkComponent, settings: CameraSettings
) -> sapien.render.RenderCameraComponent:
    """Mount the head camera on the optical-frame link, with the true intrinsics.

    Args:
        link: The link of `settings.frame`.
        settings: Camera settings of the scenario.
    """
    camera = _make_camera(
        settings.width_px,
        settings.height_px,
        settings.intrinsics(),
        settings.near_m,
        settings.far_m,
    )
    camera.set_local_pose(to_sapien(T_OPTICAL_SAPIEN))
    link.entity.add_component(camera)
    return camera


def add_free_camera(
    scene: sapien.Scene,
    eye_m: npt.ArrayLike,
    target_m: npt.ArrayLike,
    width_px: int = 640,
    height_px: int = 480,
    fovy_deg: float = 50.0,
) -> sapien.render.RenderCameraComponent:
    """A static camera at `eye_m` looking at `target_m` (world, metres), z up."""
    eye, target = np.asarray(eye_m, dtype=np.float64), np.asarray(target_m, dtype=np.float64)
    forward = (target - eye) / np.linalg.norm(target - eye)
    left = np.cross([0.0, 0.0, 1.0], forward)
    left /= np.linalg.norm(left)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([forward, left, np.cross(forward, left)])
    T[:3, 3] = eye
    fy = 0.5 * height_px / np.tan(np.radians(fovy_deg) / 2)
    camera = _make_camera(
        width_px, height_px, (fy, fy, (width_px - 1) / 2, (height_px - 1) / 2), 0.05, 50.0
    )
    entity = sapien.Entity()
    entity.add_component(camera)
    entity.set_pose(to_sapien(T))
    scene.add_entity(entity)
    return camera


def capture_rgb(
    scene: sapien.Scene, camera: sapien.render.RenderCameraComponent
) -> npt.NDArray[np.uint8]:
    """Render one RGB frame, (height, width, 3) uint8 (call after the physics step)."""
    scene.update_render()
    camera.take_picture()
    rgba = camera.get_picture("Color")  # (h, w, 4): uint8, or float32 in [0, 1]
    if rgba.dtype == np.uint8:
        return np.ascontiguousarray(rgba[:, :, :3])
    return np.ascontiguousarray((np.clip(rgba[:, :, :3], 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8))
