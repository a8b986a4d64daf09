"""ROI tracking: same accuracy as full detection, recovery, explicit replayable state."""

from __future__ import annotations

import numpy as np

from components import vision

from . import synthetic as syn


def _observation(tag_id: int, corners: list[list[int]]) -> vision.TagObservation:
    return vision.TagObservation(tag_id, np.array(corners, dtype=np.float64))


def _frames(cam, specs, poses, rng):
    out = []
    for T in poses:
        scene, truth = syn.object_scene(cam, specs, T, rng)
        out.append((syn.finish(syn.render(cam, scene, supersample=3), rng, 2.0, 0.5), truth))
    return out


def _max_err(obs, truth) -> float:
    return max(np.linalg.norm(o.corners_px - truth[o.tag_id], axis=1).max() for o in obs)


def _smooth_poses(n: int) -> list[np.ndarray]:
    return [syn.facing_camera(1.0, (0.4, 1.0, 0.0), 0.3 + 0.01 * k, (0.002 * k, -0.001 * k))
            for k in range(n)]


def test_roi_tracking_matches_full_detection(cam, plate_specs, rng) -> None:
    det = vision.TagDetector()
    state = None
    for k, (img, truth) in enumerate(_frames(cam, plate_specs, _smooth_poses(5), rng)):
        res = det.detect(img, state)
        full = det.detect(img)
        assert res.full_frame == (k == 0)
        assert [o.tag_id for o in res.observations] == [o.tag_id for o in full.observations]
        assert _max_err(res.observations, truth) < 0.15
        assert abs(_max_err(res.observations, truth) - _max_err(full.observations, truth)) < 0.05
        state = res.tracking
    assert state is not None and state.frames_since_full == 4


def test_tracking_recovers_when_the_object_jumps(cam, plate_specs, rng) -> None:
    poses = [syn.facing_camera(1.0, (0, 1, 0), 0.2, (-0.15, 0.0)),
             syn.facing_camera(0.9, (0, 1, 0), 0.2, (0.15, 0.08))]
    (img0, _), (img1, truth1) = _frames(cam, plate_specs, poses, rng)
    det = vision.TagDetector()
    first = det.detect(img0)
    res = det.detect(img1, first.tracking)
    assert res.full_frame
    assert [o.tag_id for o in res.observations] == [3, 7]
    assert _max_err(res.observations, truth1) < 0.15


def test_tracking_recovers_when_the_object_disappears_and_returns(cam, plate_specs, rng) -> None:
    (img, truth), = _frames(cam, plate_specs, _smooth_poses(1), rng)
    empty = syn.finish(syn.textured_background(cam, rng), rng, 2.0)
    det = vision.TagDetector()
    a = det.detect(img)
    b = det.detect(empty, a.tracking)
    assert b.observations == () and b.full_frame and b.tracking.tracks == ()
    c = det.detect(img, b.tracking)
    assert c.full_frame and _max_err(c.observations, truth) < 0.15
    d = det.detect(img, c.tracking)
    assert not d.full_frame and [o.tag_id for o in d.observations] == [3, 7]
    for o, p in zip(d.observations, c.observations, strict=True):
        np.testing.assert_allclose(o.corners_px, p.corners_px, atol=0.01)


def test_full_frame_search_every_period_finds_new_tags(cam, plate_specs, rng) -> None:
    (img1, _), = _frames(cam, plate_specs[:1], _smooth_poses(1), rng)
    (img2, _), = _frames(cam, plate_specs, _smooth_poses(1), rng)
    det = vision.TagDetector(vision.TagDetectorConfig(full_detection_period=3))
    state = det.detect(img1).tracking
    seen = []
    for _ in range(3):
        res = det.detect(img2, state)
        seen.append((res.full_frame, [o.tag_id for o in res.observations]))
        state = res.tracking
    assert seen == [(False, [3]), (False, [3]), (True, [3, 7])]  # frames 0 and 3 search all


def test_tracking_is_replayable_from_the_state_value(cam, plate_specs, rng) -> None:
    frames = _frames(cam, plate_specs, _smooth_poses(3), rng)

    def run() -> list[vision.DetectionResult]:
        det, state, out = vision.TagDetector(), None, []
        for img, _ in frames:
            res = det.detect(img, state)
            out.append(res)
            state = res.tracking
        return out

    a, b = run(), run()
    assert a == b
    # replay one step from its recorded state
    again = vision.TagDetector().detect(frames[2][0], a[1].tracking)
    assert again == a[2]


def test_rois_are_grown_clipped_and_merged() -> None:
    near = [_observation(1, [[10, 10], [30, 10], [30, 30], [10, 30]]),
            _observation(2, [[40, 10], [60, 10], [60, 30], [40, 30]]),
            _observation(3, [[200, 200], [220, 200], [220, 220], [200, 220]])]
    boxes = vision.compute_rois(tuple(near), 0.5, 4, (240, 320))
    assert boxes == [(0, 0, 75, 45), (186, 186, 235, 235)]
