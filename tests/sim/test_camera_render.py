"""The fast camera path draws the same picture: our shader pack gives SAPIEN's minimal pack's
bytes, and hiding the bodies out of view changes no pixel."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import numpy.typing as npt
import pytest
from conftest import PRE_DRILL_BASE

from components.scenario import Scenario
from sim.base import PlanarPose
from sim.camera import capture_rgb, culled_to_view, outside_view, set_camera_shader
from sim.errors import SimError
from sim.world import World

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def world(nominal: Scenario) -> Iterator[World]:
    w = World(nominal, seed=0, render=True)
    yield w
    w.close()


def _posture(world: World, name: str, **joints: float) -> npt.NDArray[np.float64]:
    q = np.array(world.scenario.robot.posture(name), dtype=np.float64)
    for joint, value in joints.items():
        q[world.robot.joint_names.index(joint)] = value
    return q


def _views(world: World) -> list[tuple[npt.NDArray[np.float64], PlanarPose]]:
    """Pre-drilling, home at the start, head down on the base, head turned to the side."""
    start = PlanarPose(*world.scenario.robot.base_start.as_tuple())
    return [
        (_posture(world, "pre_drill"), PRE_DRILL_BASE),
        (_posture(world, "home"), start),
        (_posture(world, "home", head_2_joint=-1.0), start),
        (_posture(world, "pre_drill", head_1_joint=1.2, head_2_joint=-0.8), PRE_DRILL_BASE),
    ]


def _world_boxes(world: World) -> npt.NDArray[np.float64]:
    world.scene.update_render()
    bodies = [b for b in world.scene.render_system.render_bodies if b.render_shapes]
    return np.array([b.get_global_aabb_fast() for b in bodies], dtype=np.float64)


def test_culling_changes_no_pixel(world: World) -> None:
    culled = []
    for q, base in _views(world):
        world.reset_robot(q, base)
        world.step()
        assert world.camera is not None
        culled.append(int(outside_view(world.camera, _world_boxes(world)).sum()))
        fast = capture_rgb(world.scene, world.camera)
        np.testing.assert_array_equal(fast, capture_rgb(world.scene, world.camera, cull=False))
    assert min(culled) > 0, culled  # every view hides some bodies: the test exercises culling


def test_culling_restores_visibility(world: World) -> None:
    world.reset_robot(*_views(world)[0])
    world.step()
    assert world.camera is not None
    bodies = world.scene.render_system.render_bodies
    before = [b.visibility for b in bodies]
    with culled_to_view(world.scene, world.camera):
        assert min(b.visibility for b in bodies) == 0.0
    assert [b.visibility for b in bodies] == before


def test_outside_view_keeps_boxes_seen_and_drops_the_others(world: World) -> None:
    world.reset_robot(*_views(world)[0])
    world.step()
    assert world.camera is not None
    world.scene.update_render()
    T = world.T_world_camera()  # optical frame: z forward, x right, y down

    def box(center_cam: tuple[float, float, float], half_m: float) -> npt.NDArray[np.float64]:
        """A world-aligned cube around a point given in the camera frame, (2, 3)."""
        c = T[:3, :3] @ np.array(center_cam) + T[:3, 3]
        return np.stack([c - half_m, c + half_m])

    # The image's half width at 1 m is ~0.55 m: `edge` straddles the right border.
    ahead, behind = box((0.0, 0.0, 1.0), 0.05), box((0.0, 0.0, -1.0), 0.05)
    aside, edge = box((3.0, 0.0, 1.0), 0.05), box((0.55, 0.0, 1.0), 0.3)
    beyond_far = box((0.0, 0.0, world.camera.get_far() + 1.0), 0.05)
    out = outside_view(world.camera, np.stack([ahead, behind, aside, edge, beyond_far]))
    assert out.tolist() == [False, True, True, False, True]


def test_our_shader_pack_gives_sapien_minimal_bytes(nominal: Scenario) -> None:
    # SAPIEN's pack adds image-based lighting from a black environment map and a composite
    # pass over an opaque scene: both add nothing, so the bytes must be the same.
    images = []
    for shader in ("sapien_minimal", "minimal"):
        w = World(nominal, seed=0, render=True, shader=shader)
        try:
            for q, base in _views(w)[:2]:
                w.reset_robot(q, base)
                w.step()
                images.append(w.render_true())
        finally:
            w.close()
    for sapien_image, ours in zip(images[:2], images[2:], strict=True):
        np.testing.assert_array_equal(ours, sapien_image)


def test_unknown_shader_is_refused() -> None:
    with pytest.raises(SimError, match="unknown camera shader 'fancy'"):
        set_camera_shader("fancy")
