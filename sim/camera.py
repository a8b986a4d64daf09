"""Cameras: the head RGB camera on the optical frame, and a free overview camera.

SAPIEN cameras look along their +x with z up; an optical frame looks along +z with y down:
`T_optical_sapien` maps one to the other. SAPIEN's principal point is half a pixel off
OpenCV's convention (OpenCV puts pixel centres at integers): cx_sapien = cx_opencv + 0.5.

Shader ``minimal`` is our pack (`sim/shader_pack.py`): SAPIEN's ``minimal`` pack
without its image-based lighting and composite pass, which only add zero to our opaque scenes
under SAPIEN's black environment map (same bytes, ~40 % less time a frame, first frame ~0.15 s
instead of 4–7 s); ``sapien_minimal`` keeps SAPIEN's pack, for comparison in ``bench/sim.py``.
Pictures are 8-bit (``r8g8b8a8unorm``) unless asked otherwise: less memory traffic in
lavapipe and no float→uint8 conversion. `capture_rgb` also hides, for the one picture,
the bodies whose bounding box is outside the camera's view: SAPIEN does no frustum culling,
and Tiago's hidden meshes (base, wheels, antennas) cost vertex work in every frame.
Pitfall (SAPIEN 3.0.3): ``camera.get_picture_names()`` crashes the process; do not call it.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import cv2
import numpy as np
import numpy.typing as npt
import sapien

from components.scenario import CameraSettings
from sim.errors import SimError
from sim.poses import to_sapien
from sim.shader_pack import opaque_minimal_pack

T_OPTICAL_SAPIEN = np.array(
    [[0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)


SHADERS = ("minimal", "sapien_minimal", "default")  # ours (`sim.shader_pack`), SAPIEN's two
CULL_MARGIN_PX = 2.0  # frustum culling keeps bodies this close outside the image


def set_camera_shader(name: str, eight_bit: bool = True) -> None:
    """Select the camera shader for cameras created afterwards.

    Args:
        name: ``minimal`` (ours, fast), ``sapien_minimal`` or ``default`` (SAPIEN's packs).
        eight_bit: With the minimal packs: 8-bit pictures (faster); the ``default`` shader
            keeps its float pictures.
    """
    if name not in SHADERS:
        raise SimError(f"unknown camera shader {name!r}; expected one of {sorted(SHADERS)}")
    if name == "default":
        sapien.render.set_camera_shader_dir("default")
        return
    ours = name == "minimal"
    sapien.render.set_camera_shader_dir(str(opaque_minimal_pack()) if ours else "minimal")
    color = "r8g8b8a8unorm" if eight_bit else "r32g32b32a32sfloat"
    sapien.render.set_picture_format("Color", color)
    if not ours:  # SAPIEN's pack also renders these (ours does not)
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


def _box_corners(boxes: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """(n, 2, 3) axis-aligned boxes (min, max) → (n, 8, 3) corners."""
    pick = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    return np.stack([boxes[:, pick[:, a], a] for a in range(3)], axis=-1)


def outside_view(
    camera: sapien.render.RenderCameraComponent, boxes: npt.NDArray[np.float64]
) -> npt.NDArray[np.bool_]:
    """Which world boxes lie wholly outside the camera's view (frustum, with a margin).

    A box is outside when its 8 corners are all on the outer side of one of the frustum's
    6 planes: conservative, a box crossing a frustum edge is kept.

    Args:
        camera: The camera.
        boxes: (n, 2, 3) world axis-aligned boxes (min, max corners), metres.

    Returns:
        (n,) True for the boxes the camera cannot see.
    """
    extrinsic = np.asarray(camera.get_extrinsic_matrix(), dtype=np.float64)  # world → OpenCV
    p = _box_corners(boxes) @ extrinsic[:, :3].T + extrinsic[:, 3]
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    K = np.asarray(camera.get_intrinsic_matrix(), dtype=np.float64)
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    m = CULL_MARGIN_PX
    w, h = camera.get_width(), camera.get_height()
    # Each plane as "value >= 0 inside"; the 4 side planes pass through the camera centre.
    planes = (
        fx * x + (cx + m) * z,
        (w + m - cx) * z - fx * x,
        fy * y + (cy + m) * z,
        (h + m - cy) * z - fy * y,
        z - camera.get_near(),
        camera.get_far() - z,
    )
    return np.any([np.all(v < 0.0, axis=1) for v in planes], axis=0)


def hide_out_of_view(
    scene: sapien.Scene, camera: sapien.render.RenderCameraComponent
) -> list[tuple[sapien.render.RenderBodyComponent, float]]:
    """Hide the render bodies outside the camera's view; returns them with their visibility,
    for `restore_visibility`.

    The picture is the same: hidden bodies would cover no pixel. Not with a shadow-casting
    light (a body out of view may shadow one in view): then nothing is hidden.
    """
    system = scene.render_system
    if any(light.shadow for light in system.lights):
        return []
    bodies = [b for b in system.render_bodies if b.render_shapes and b.visibility > 0.0]
    boxes = np.array([b.get_global_aabb_fast() for b in bodies], dtype=np.float64)
    out = outside_view(camera, boxes.reshape(-1, 2, 3))
    hidden = [(b, b.visibility) for b, o in zip(bodies, out, strict=True) if o]
    for body, _ in hidden:
        body.visibility = 0.0
    return hidden


def restore_visibility(hidden: list[tuple[sapien.render.RenderBodyComponent, float]]) -> None:
    """Undo `hide_out_of_view`."""
    for body, v in hidden:
        body.visibility = v


@contextmanager
def culled_to_view(
    scene: sapien.Scene, camera: sapien.render.RenderCameraComponent
) -> Iterator[None]:
    """Hide the render bodies outside the camera's view, restore them on exit."""
    hidden = hide_out_of_view(scene, camera)
    try:
        yield
    finally:
        restore_visibility(hidden)


def rgba_to_rgb(rgba: npt.NDArray[np.uint8] | npt.NDArray[np.float32]) -> npt.NDArray[np.uint8]:
    """A ``Color`` picture, (h, w, 4) uint8 or float32 in [0, 1], as (h, w, 3) uint8 RGB."""
    if rgba.dtype == np.uint8:
        return np.asarray(cv2.cvtColor(rgba, cv2.COLOR_RGBA2RGB), dtype=np.uint8)
    return np.ascontiguousarray((np.clip(rgba[:, :, :3], 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8))


class RenderInFlight:
    """A picture being rendered: making one submits it, `finish` waits for it and returns it.

    The renderer (lavapipe's threads) works while the caller goes on, e.g. with physics
    steps: the picture is of the scene when `start` ran, as long as nothing updates the
    render state (`scene.update_render`) before `finish`. The bodies hidden for the picture
    stay hidden until then.
    """

    def __init__(
        self, scene: sapien.Scene, camera: sapien.render.RenderCameraComponent, cull: bool = True
    ) -> None:
        scene.update_render()
        self._camera = camera
        self._hidden = hide_out_of_view(scene, camera) if cull else []
        camera.take_picture()

    def finish(self) -> npt.NDArray[np.uint8]:
        """The RGB frame, (height, width, 3) uint8 (blocks until it is rendered)."""
        try:
            return rgba_to_rgb(self._camera.get_picture("Color"))
        finally:
            restore_visibility(self._hidden)
            self._hidden = []


def capture_rgb(
    scene: sapien.Scene, camera: sapien.render.RenderCameraComponent, cull: bool = True
) -> npt.NDArray[np.uint8]:
    """Render one RGB frame, (height, width, 3) uint8 (call after the physics step).

    Args:
        scene: The scene.
        camera: The camera.
        cull: Hide the bodies out of view for the picture (same picture, faster).
    """
    return RenderInFlight(scene, camera, cull).finish()
