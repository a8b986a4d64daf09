"""TagDetector on synthetic images with exact ground truth: accuracy, robustness, no false hits."""

from __future__ import annotations

import numpy as np
import pytest

from components import vision

from . import synthetic as syn


def _plate_image(cam, specs, T, rng, noise=2.0, blur=0.5):
    scene, truth = syn.object_scene(cam, specs, T, rng)
    return syn.finish(syn.render(cam, scene), rng, noise, blur), truth


def _corner_errors(obs, truth) -> np.ndarray:
    return np.array([np.linalg.norm(o.corners_px - truth[o.tag_id], axis=1).max() for o in obs])


@pytest.mark.parametrize("distance_m", [0.6, 0.9, 1.2])
def test_corners_are_subpixel_accurate(cam, plate_specs, rng, distance_m) -> None:
    T = syn.facing_camera(distance_m, (0.3, 1.0, 0.1), 0.5, (0.03, -0.02))
    img, truth = _plate_image(cam, plate_specs, T, rng)
    obs = vision.TagDetector().detect(img).observations
    assert [o.tag_id for o in obs] == [3, 7]
    assert _corner_errors(obs, truth).max() < 0.15


def test_edge_refinement_beats_raw_quad_corners(cam, plate_specs, rng) -> None:
    T = syn.facing_camera(1.0, (1.0, 0.2, 0.0), 0.4)
    img, truth = _plate_image(cam, plate_specs, T, rng)
    raw = vision.TagDetector(vision.TagDetectorConfig(refine_edges=False, decimation=1)).detect(img)
    refined = vision.TagDetector().detect(img)
    assert _corner_errors(refined.observations, truth).max() < 0.15
    assert _corner_errors(raw.observations, truth).max() > 0.3


@pytest.mark.parametrize("quarter_turns", [1, 2, 3])
def test_corner_order_follows_the_tag_when_rotated_in_plane(cam, rng, quarter_turns) -> None:
    spec = (syn.TagSpec(11, 0.08, np.eye(4)),)
    T = syn.facing_camera(0.8, (0.0, 0.0, 1.0), quarter_turns * np.pi / 2 + 0.2)
    scene, truth = syn.object_scene(cam, spec, T, rng, plate_size_m=None)
    img = syn.finish(syn.render(cam, scene), rng, 1.0)
    (obs,) = vision.TagDetector().detect(img).observations
    assert obs.tag_id == 11
    np.testing.assert_allclose(obs.corners_px, truth[11], atol=0.15)


def test_unknown_ids_are_returned_for_the_caller_to_count(cam, rng) -> None:
    specs = (syn.TagSpec(500, 0.07, np.eye(4)),)
    scene, _ = syn.object_scene(cam, specs, syn.facing_camera(0.9), rng, plate_size_m=None)
    obs = vision.TagDetector().detect(syn.finish(syn.render(cam, scene), rng, 1.0)).observations
    assert [o.tag_id for o in obs] == [500]


@pytest.mark.parametrize(("noise", "blur"), [(6.0, 0.0), (2.0, 1.5), (4.0, 1.0)])
def test_noise_and_blur_keep_corners_accurate(cam, plate_specs, rng, noise, blur) -> None:
    T = syn.facing_camera(0.8, (0.5, 1.0, 0.0), 0.3)
    img, truth = _plate_image(cam, plate_specs, T, rng, noise, blur)
    obs = vision.TagDetector().detect(img).observations
    assert [o.tag_id for o in obs] == [3, 7]
    assert _corner_errors(obs, truth).max() < 0.3


def test_small_tags_found_through_decimation_by_full_resolution_decoding(cam, rng) -> None:
    specs = (syn.TagSpec(21, 0.05, np.eye(4)),)  # ~23 px: cells of 3 px, 1.5 px once decimated
    scene, truth = syn.object_scene(cam, specs, syn.facing_camera(1.2, (1, 1, 0), 0.3), rng,
                                  plate_size_m=None)
    img = syn.finish(syn.render(cam, scene), rng, 2.0, 0.5)
    obs = vision.TagDetector(vision.TagDetectorConfig(decimation=2)).detect(img).observations
    assert [o.tag_id for o in obs] == [21]
    assert _corner_errors(obs, truth).max() < 0.25


def _no_tag_scenes(cam, rng):
    yield "noise", syn.finish(rng.uniform(0, 255, (cam.height_px, cam.width_px)))
    yield "texture", syn.finish(syn.textured_background(cam, rng, contrast=80.0), rng, 3.0)
    for name, tex in [("checkerboard", syn.checkerboard_texture(9, 16)),
                      ("blocks", syn.random_blocks_texture(rng, 24, 8))]:
        for tilt in (0.0, 0.6):
            plane = syn.PlanarTexture(tex, 0.003)
            scene = syn.Scene(syn.textured_background(cam, rng),
                            ((plane, syn.facing_camera(0.8, (1, 0.5, 0), tilt)),))
            yield f"{name}{tilt}", syn.finish(syn.render(cam, scene, supersample=2), rng, 2.0)


def test_no_false_positives_without_tags(cam, rng) -> None:
    det = vision.TagDetector(vision.TagDetectorConfig(decimation=1))
    det2 = vision.TagDetector()
    for name, img in _no_tag_scenes(cam, rng):
        assert det.detect(img).observations == (), name
        assert det2.detect(img).observations == (), name


def test_same_input_gives_identical_bytes(cam, plate_specs, rng) -> None:
    img, _ = _plate_image(cam, plate_specs, syn.facing_camera(1.0, (1, 1, 0), 0.3), rng)
    a = vision.TagDetector().detect(img.copy())
    b = vision.TagDetector().detect(img.copy())
    assert a == b
    assert b"".join(o.corners_px.tobytes() for o in a.observations) == b"".join(
        o.corners_px.tobytes() for o in b.observations)


@pytest.mark.parametrize("bad", [np.zeros((48, 64), np.float32), np.zeros((48, 64, 3), np.uint8),
                                 np.zeros((8, 8), np.uint8)])
def test_bad_image_raises_invalid_input(bad) -> None:
    with pytest.raises(vision.InvalidInput, match="image"):
        vision.TagDetector().detect(bad)


@pytest.mark.parametrize(("field", "value"), [("decimation", 0), ("threshold_window_min_px", 4),
                                              ("full_detection_period", 0), ("max_hamming", 9)])
def test_bad_config_fails_at_construction_naming_the_field(field, value) -> None:
    with pytest.raises(vision.InvalidConfig, match=f"TagDetectorConfig.{field}"):
        vision.TagDetectorConfig(**{field: value})
