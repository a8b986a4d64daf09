"""The head camera sees the tags at the pre-drilling pose; intrinsics follow OpenCV's convention."""

from __future__ import annotations

from collections.abc import Iterator

import cv2
import numpy as np
import pytest
from conftest import PRE_DRILL_BASE

from components.scenario import Scenario
from sim.tags import tag_dictionary
from sim.world import World

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def world(nominal: Scenario) -> Iterator[World]:
    w = World(nominal, seed=0, render=True)
    w.reset_robot(nominal.robot.posture("pre_drill"), PRE_DRILL_BASE)
    w.step()
    yield w
    w.close()


def _detect(image: np.ndarray) -> dict[int, np.ndarray]:
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    detector = cv2.aruco.ArucoDetector(tag_dictionary(), params)
    corners, ids, _ = detector.detectMarkers(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY))
    return (
        {}
        if ids is None
        else {int(i): c.reshape(4, 2) for i, c in zip(ids.ravel(), corners, strict=True)}
    )


def test_part_and_drill_tags_detected_at_pre_drill_pose(world: World) -> None:
    # The start pose is ~2 m from the part (tags ~20 px): the test uses the pre-drilling pose.
    image = world.render_true()
    assert image.shape == (480, 640, 3) and image.dtype == np.uint8
    found = _detect(image)
    assert 10 in found, f"drill tag not found; found {sorted(found)}"
    assert len({0, 1, 2, 3} & set(found)) >= 2, f"found {sorted(found)}"


def test_tag_corners_project_where_detected(world: World) -> None:
    # Verifies the camera mount and the OpenCV principal point (SAPIEN's is +0.5 px).
    found = _detect(world.render_true())
    errors = np.concatenate(
        [world.project(world.tag_corners_world(i)) - c for i, c in found.items()]
    )
    assert np.max(np.abs(errors)) < 1.5, errors
    # A half-pixel principal-point error would shift every corner by 0.5 px.
    assert np.all(np.abs(errors.mean(axis=0)) < 0.2), errors.mean(axis=0)
