"""An object seen by one doubtful tag is not reported: a flipped pose is worse than none.

The corners are those of the box flip's table tag (id 30, 8 cm) in head camera images of two
recorded runs (seed 0, issue 10), with the true tag pose from the simulator's ground truth.
In the doubtful images one corner is 3-5 px off: the better IPPE solution is then ~60° from
the truth; the controller took it for the box 285 mm / 1.09 rad off its place on the table
and pushed Talos over. One of them (`_BAD_FIT`) is not even ambiguous by the ratio test: only
its poor fit (0.6 px where clean corners fit to ~0.1 px) gives it away.
"""

from __future__ import annotations

import numpy as np
import pytest

from components import vision

from . import synthetic as syn

_F_PX = 461.03571047307986  # the scenario camera: 640x480, 55° vertical field of view
_K = np.array([[_F_PX, 0.0, 319.5], [0.0, _F_PX, 239.5], [0.0, 0.0, 1.0]])

_CLEAR = (  # image of t = 32.1 s: ambiguity 0.16
    (93.96013387757853, 427.981022195195),
    (95.67346702846241, 363.9740593215826),
    (153.86292228357635, 349.1171407269655),
    (155.97945165094936, 411.3319411075259),
)
_T_CAM_TAG_CLEAR = np.array(
    [
        [-0.2159, -0.9632, -0.1602, -0.2457],
        [-0.8389, 0.2669, -0.4743, 0.1861],
        [0.4996, 0.0320, -0.8657, 0.5817],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
_AMBIGUOUS = (  # image of t = 32.2 s: ambiguity 0.91, the better solution 61° off
    (100.24454254024319, 426.21080468301477),
    (102.41963219105308, 361.92325848409183),
    (160.08009912758033, 350.89792726550775),
    (161.90968817107597, 410.0668626251246),
)
_T_CAM_TAG_AMBIGUOUS = np.array(
    [
        [-0.2068, -0.9644, -0.1646, -0.2395],
        [-0.8387, 0.2614, -0.4777, 0.1858],
        [0.5038, 0.0393, -0.8629, 0.5859],
        [0.0, 0.0, 0.0, 1.0],
    ]
)


_BAD_FIT = (  # second run, t = 42.2 s: ambiguity 0.57, fit 0.60 px, the better solution 58° off
    (99.03572318984168, 424.4238388268455),
    (100.81429289621472, 359.522843434517),
    (159.07998065222432, 350.59181681167803),
    (160.92186199065614, 408.58021803785533),
)
_T_CAM_TAG_BAD_FIT = np.array(
    [
        [-0.2082, -0.9651, -0.1591, -0.2400],
        [-0.8400, 0.2597, -0.4763, 0.1828],
        [0.5010, 0.0345, -0.8648, 0.5833],
        [0.0, 0.0, 0.0, 1.0],
    ]
)


def _table() -> tuple[vision.TagPlacement, ...]:
    # the tag's pose in the table frame does not matter here: the object frame is the tag's
    return (vision.TagPlacement(30, "table", 0.08, np.eye(4)),)


def _observation(corners: tuple[tuple[float, float], ...]) -> vision.TagObservation:
    return vision.TagObservation(30, np.array(corners))


def test_a_clear_single_tag_gives_the_true_pose() -> None:
    camera = vision.CameraModel(_K)
    est = vision.estimate_object_pose([_observation(_CLEAR)], _table(), camera)
    assert est is not None and est.tag_ids == (30,)
    pos_mm, rot_deg = syn.pose_error(est.T_cam_object, _T_CAM_TAG_CLEAR)
    assert pos_mm <= 10.0 and rot_deg <= 2.0


def test_an_ambiguous_single_tag_gives_no_pose_rather_than_a_flipped_one() -> None:
    camera = vision.CameraModel(_K)
    tag = vision.estimate_tag_pose(_observation(_AMBIGUOUS), 0.08, camera)
    assert tag.ambiguity > 0.85  # the hazard: its best solution is the flipped one
    assert syn.pose_error(tag.T_cam_tag, _T_CAM_TAG_AMBIGUOUS)[1] > 45.0
    assert vision.estimate_object_pose([_observation(_AMBIGUOUS)], _table(), camera) is None


def test_a_single_tag_with_a_bad_corner_gives_no_pose_rather_than_a_flipped_one() -> None:
    camera = vision.CameraModel(_K)
    tag = vision.estimate_tag_pose(_observation(_BAD_FIT), 0.08, camera)
    assert tag.ambiguity < 0.6 and tag.reprojection_rms_px > 0.5  # not ambiguous, fits poorly
    assert syn.pose_error(tag.T_cam_tag, _T_CAM_TAG_BAD_FIT)[1] > 45.0
    assert vision.estimate_object_pose([_observation(_BAD_FIT)], _table(), camera) is None


def test_the_single_tag_limits_can_be_lifted_and_are_checked() -> None:
    camera = vision.CameraModel(_K)
    keep_all = vision.PoseEstimatorConfig(
        max_single_tag_reprojection_px=1.5, max_single_tag_ambiguity=1.0
    )
    for corners in (_AMBIGUOUS, _BAD_FIT):
        est = vision.estimate_object_pose([_observation(corners)], _table(), camera, keep_all)
        assert est is not None
    for bad in (0.0, 1.5, float("nan")):
        with pytest.raises(vision.InvalidConfig, match="max_single_tag_ambiguity"):
            vision.PoseEstimatorConfig(max_single_tag_ambiguity=bad)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(vision.InvalidConfig, match="max_single_tag_reprojection_px"):
            vision.PoseEstimatorConfig(max_single_tag_reprojection_px=bad)
