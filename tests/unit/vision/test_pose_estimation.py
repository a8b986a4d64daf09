"""Tag and object poses from synthetic images: mm-level accuracy, outliers, occlusion, errors."""

from __future__ import annotations

import numpy as np
import pytest

from components import vision

from . import synthetic as syn
from .conftest import tag_map_of


def _observation(tag_id: int, corners: list[list[int]]) -> vision.TagObservation:
    return vision.TagObservation(tag_id, np.array(corners, dtype=np.float64))


def _detect(cam, specs, T, rng, noise=2.0, blur=0.5, occluder=None, plate=(0.40, 0.16)):
    scene, truth = syn.object_scene(cam, specs, T, rng, plate_size_m=plate)
    img = syn.render(cam, scene)
    if occluder is not None:
        img = syn.occlude(img, occluder(truth))
    return vision.TagDetector().detect(syn.finish(img, rng, noise, blur)).observations, truth


# 6 cm tags at 1.2 m seen nearly face-on are noise-limited to ~1-2 mm (depth/tilt coupling of
# a small planar layout; 0.03 px of corner noise alone gives 0.5 mm median, 1.3 mm p90), so the
# farthest case uses the 8 cm layout.
@pytest.mark.parametrize(("size_m", "distance_m"),
                         [(0.06, 0.6), (0.06, 0.8), (0.06, 1.0), (0.08, 1.0), (0.08, 1.2)])
@pytest.mark.parametrize("tilt", [(0.2, 1.0, 0.0, 0.2), (1.0, 0.3, 0.2, 0.6)])
def test_object_pose_is_millimetre_accurate(cam, camera, rng, size_m, distance_m, tilt) -> None:
    specs = syn.plate_tags(size_m, 0.16, (3, 7))
    T = syn.facing_camera(distance_m, tilt[:3], tilt[3], (0.04, -0.03))
    obs, _ = _detect(cam, specs, T, rng)
    (est,) = vision.estimate_object_poses(obs, tag_map_of(specs), camera)
    pos_mm, rot_deg = syn.pose_error(est.T_cam_object, T)
    assert est.object_name == "plate" and est.tag_ids == (3, 7) and est.n_tags == 2
    assert pos_mm <= 1.0
    assert rot_deg <= 0.5
    assert est.reprojection_rms_px < 0.2


def test_three_tag_layout_with_eight_cm_tags(cam, camera, rng) -> None:
    specs = syn.plate_tags(0.08, 0.13, (10, 11, 12))
    T = syn.facing_camera(1.1, (0.5, 1.0, 0.0), 0.5)
    obs, _ = _detect(cam, specs, T, rng, plate=(0.45, 0.14))
    (est,) = vision.estimate_object_poses(obs, tag_map_of(specs), camera)
    pos_mm, rot_deg = syn.pose_error(est.T_cam_object, T)
    assert est.tag_ids == (10, 11, 12)
    assert pos_mm <= 1.0 and rot_deg <= 0.3


@pytest.mark.parametrize(("noise", "blur"), [(6.0, 0.0), (2.0, 1.5)])
def test_noise_and_blur_keep_the_pose_within_a_millimetre(cam, camera, plate_specs, plate_map,
                                                           rng, noise, blur) -> None:
    T = syn.facing_camera(0.9, (0.2, 1.0, 0.3), 0.4)
    obs, _ = _detect(cam, plate_specs, T, rng, noise, blur)
    (est,) = vision.estimate_object_poses(obs, plate_map, camera)
    assert syn.pose_error(est.T_cam_object, T)[0] <= 1.0


def _half_of(tag_id: int):
    def polygon(truth):
        c = truth[tag_id]
        centre = c.mean(axis=0)
        grow = 1.4 * (c - centre) + centre  # cover the white margin too
        return np.array([grow[0], (grow[0] + grow[1]) / 2, (grow[3] + grow[2]) / 2, grow[3]])
    return polygon


def test_half_occluded_tag_is_rejected_or_harmless(cam, camera, plate_specs, plate_map,
                                                   rng) -> None:
    T = syn.facing_camera(0.9, (0.3, 1.0, 0.0), 0.3)
    obs, _ = _detect(cam, plate_specs, T, rng, occluder=_half_of(7))
    (est,) = vision.estimate_object_poses(obs, plate_map, camera)
    assert 3 in est.tag_ids
    assert syn.pose_error(est.T_cam_object, T)[0] <= 1.5


def test_fully_occluded_tag_leaves_the_other_one(cam, camera, plate_specs, plate_map,
                                                 rng) -> None:
    T = syn.facing_camera(0.8, (0.3, 1.0, 0.0), 0.5)

    def whole(truth):
        c = truth[3]
        return 1.5 * (c - c.mean(axis=0)) + c.mean(axis=0)

    obs, _ = _detect(cam, plate_specs, T, rng, occluder=whole)
    (est,) = vision.estimate_object_poses(obs, plate_map, camera)
    assert est.tag_ids == (7,)
    assert syn.pose_error(est.T_cam_object, T)[0] <= 3.0  # one 6 cm tag only


def test_tag_with_wrong_placement_is_rejected_by_consensus(cam, camera, rng) -> None:
    specs = syn.plate_tags(0.06, 0.12, (3, 7, 9))
    T = syn.facing_camera(0.9, (0.3, 1.0, 0.0), 0.4)
    obs, _ = _detect(cam, specs, T, rng, plate=(0.40, 0.16))
    wrong = list(specs)
    moved = specs[2].T_object_tag.copy()
    moved[1, 3] += 0.02  # the map says tag 9 is 2 cm off where it is
    wrong[2] = syn.TagSpec(9, 0.06, moved)
    (est,) = vision.estimate_object_poses(obs, tag_map_of(tuple(wrong)), camera)
    assert est.tag_ids == (3, 7) and est.rejected_tag_ids == (9,)
    assert syn.pose_error(est.T_cam_object, T)[0] <= 1.0


def test_single_tag_at_sixty_degrees(cam, camera, rng) -> None:
    spec = (syn.TagSpec(5, 0.08, np.eye(4)),)
    T = syn.facing_camera(0.8, (0.0, 1.0, 0.0), np.radians(60.0), (0.02, 0.01))
    obs, _ = _detect(cam, spec, T, rng, plate=None)
    (o,) = obs
    tag = vision.estimate_tag_pose(o, 0.08, camera)
    pos_mm, rot_deg = syn.pose_error(tag.T_cam_tag, T)
    assert pos_mm <= 1.5 and rot_deg <= 1.0
    assert tag.ambiguity < 0.5  # a steep view is not ambiguous


def test_unknown_and_foreign_tags_are_ignored(camera, plate_map) -> None:
    obs = [_observation(400, [[0, 0], [10, 0], [10, 10], [0, 10]])]
    assert vision.estimate_object_poses(obs, plate_map, camera) == ()
    assert vision.estimate_object_pose(obs, plate_map.tags_of("plate"), camera) is None


def test_same_input_gives_identical_pose_bytes(cam, camera, plate_specs, plate_map, rng) -> None:
    obs, _ = _detect(cam, plate_specs, syn.facing_camera(1.0, (1, 1, 0), 0.3), rng)
    a = vision.estimate_object_poses(obs, plate_map, camera)
    b = vision.estimate_object_poses(list(obs), plate_map, camera)
    assert a[0].T_cam_object.tobytes() == b[0].T_cam_object.tobytes()


@pytest.mark.parametrize("K", [np.eye(2), np.zeros((3, 3)), np.full((3, 3), np.nan),
                               np.array([[500.0, 0, 320], [0, 500, 240], [0, 1, 1]])])
def test_bad_intrinsics_raise_invalid_input(K) -> None:
    with pytest.raises(vision.InvalidInput):
        vision.CameraModel(K)
    assert issubclass(vision.InvalidInput, vision.VisionError)


def test_bad_distortion_and_tag_size_raise(camera) -> None:
    with pytest.raises(vision.InvalidInput, match="dist_coeffs"):
        vision.CameraModel(camera.K, np.zeros(3))
    o = _observation(1, [[0, 0], [10, 0], [10, 10], [0, 10]])
    with pytest.raises(vision.InvalidInput, match="tag 1: size_m"):
        vision.estimate_tag_pose(o, 0.0, camera)


def test_bad_pose_config_fails_at_construction() -> None:
    with pytest.raises(vision.InvalidConfig, match="max_tag_reprojection_px"):
        vision.PoseEstimatorConfig(max_tag_reprojection_px=0.0)
