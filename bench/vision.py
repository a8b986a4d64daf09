"""Benchmark of AprilTag detectors on synthetic 640x480 frames of a two-tag plate at ~1 m.

Compares, on the same frames: cv2.aruco (default, CORNER_REFINE_SUBPIX, CORNER_REFINE_APRILTAG),
pupil-apriltags (the AprilTag C library) and our ``TagDetector`` (full frame every frame, and
with ROI tracking). For each: median detection time per frame, tag corner error, and the plate
pose error from all corners (our ``estimate_object_pose``, the same for all detectors), plus
single-tag IPPE pose error.

Each run renders a smooth trajectory of the plate (a video-like sequence, so ROI tracking has
something to track) and times every detector on every frame, ``--repeats`` times.

Usage: python bench/vision.py [--runs 3] [--frames 30] [--repeats 5] [--threads N]
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import cast

import cv2
import numpy as np
import pupil_apriltags

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from components import vision
from components.vision.rigid import rotation_angle_rad
from tests.unit.vision import synthetic as syn

TAG_SIZE_M = 0.06
SPACING_M = 0.16
IDS = (3, 7)
Corners = dict[int, np.ndarray]  # tag id -> (4, 2) px, cv2.aruco order, OpenCV convention


def make_sequence(seed: int, n_frames: int, cam: syn.PinholeCamera) -> list[tuple]:
    """Frames (image uint8, T_cam_plate, true corners) of the plate moving smoothly at ~1 m."""
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    tilt0 = rng.uniform(0.1, 0.5)
    frames = []
    for k in range(n_frames):
        s = k / max(1, n_frames - 1)
        T = syn.facing_camera(
            1.0 + 0.03 * np.sin(2 * np.pi * s),
            axis,
            tilt0 + 0.1 * s,
            (0.06 * np.cos(2 * np.pi * s) - 0.03, 0.04 * s - 0.02),
        )
        scene, truth = syn.object_scene(cam, syn.plate_tags(TAG_SIZE_M, SPACING_M, IDS), T, rng)
        img = syn.finish(syn.render(cam, scene), rng, noise_sigma=2.0, blur_sigma_px=0.6)
        frames.append((img, T, truth))
    return frames


def aruco_method(refinement: int, shift_px: float) -> Callable[[np.ndarray], Corners]:
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = refinement
    det = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11), params
    )

    def run(img: np.ndarray) -> Corners:
        corners, ids, _ = det.detectMarkers(img)
        if ids is None:
            return {}
        return {
            int(i): c.reshape(4, 2).astype(np.float64) + shift_px
            for c, i in zip(corners, ids.ravel(), strict=True)
        }

    return run


def pupil_method() -> Callable[[np.ndarray], Corners]:
    det = pupil_apriltags.Detector(families="tag36h11")

    def run(img: np.ndarray) -> Corners:
        # pupil's annotations are off: detect() returns a list of Detection, and their
        # `corners` (declared None) are a (4, 2) array.
        found = cast("list[pupil_apriltags.Detection]", det.detect(img))
        # measured: pupil's corners are (TR, TL, BL, BR) of the cv2.aruco marker image, with
        # pixel centres at +0.5
        return {
            r.tag_id: np.asarray(r.corners)[[1, 0, 3, 2]].astype(np.float64) - 0.5 for r in found
        }

    return run


def ours_method(tracking: bool) -> Callable[[np.ndarray], Corners]:
    det = vision.TagDetector(vision.TagDetectorConfig(roi_tracking=tracking))
    state: list[vision.TrackingState | None] = [None]

    def run(img: np.ndarray) -> Corners:
        res = det.detect(img, state[0])
        state[0] = res.tracking if tracking else None
        return {o.tag_id: np.asarray(o.corners_px) for o in res.observations}

    def reset() -> None:
        state[0] = None

    run.reset = reset  # type: ignore[attr-defined]
    return run


def pose_errors(
    corners: Corners, T_true: np.ndarray, camera: vision.CameraModel, tag_map: vision.TagMap
) -> tuple[float, float, float]:
    """(plate position mm, plate orientation deg, single-tag position mm); nan if missing."""
    obs = [vision.TagObservation(i, c) for i, c in corners.items() if i in IDS]
    est = vision.estimate_object_pose(obs, tag_map.tags_of("plate"), camera)
    if est is None:
        return (np.nan, np.nan, np.nan)
    E = est.T_cam_object
    pos = float(np.linalg.norm(E[:3, 3] - T_true[:3, 3]) * 1e3)
    rot = float(np.degrees(rotation_angle_rad(E[:3, :3].T @ T_true[:3, :3])))
    single = np.nan
    if IDS[0] in corners:
        obs0 = vision.TagObservation(IDS[0], corners[IDS[0]])
        tag = vision.estimate_tag_pose(obs0, TAG_SIZE_M, camera)
        placement = tag_map.get(IDS[0])
        assert placement is not None  # the map is built from IDS
        T_tag = T_true @ placement.T_object_tag
        single = float(np.linalg.norm(tag.T_cam_tag[:3, 3] - T_tag[:3, 3]) * 1e3)
    return pos, rot, single


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--threads", type=int, default=-1, help="cv2.setNumThreads (-1: default)")
    args = ap.parse_args()
    if args.threads >= 0:
        cv2.setNumThreads(args.threads)
    cam = syn.default_camera()
    camera = vision.CameraModel(cam.K)
    tag_map = vision.TagMap(
        tuple(
            vision.TagPlacement(s.tag_id, "plate", s.size_m, s.T_object_tag)
            for s in syn.plate_tags(TAG_SIZE_M, SPACING_M, IDS)
        )
    )
    methods: dict[str, Callable[[np.ndarray], Corners]] = {
        "aruco default": aruco_method(cv2.aruco.CORNER_REFINE_NONE, 0.0),
        "aruco SUBPIX (cornerSubPix)": aruco_method(cv2.aruco.CORNER_REFINE_SUBPIX, 0.0),
        "aruco APRILTAG (-0.5 px)": aruco_method(cv2.aruco.CORNER_REFINE_APRILTAG, -0.5),
        "pupil-apriltags": pupil_method(),
        "ours, full frame": ours_method(False),
        "ours, ROI tracking": ours_method(True),
    }
    times: dict[str, list[float]] = {m: [] for m in methods}
    stats: dict[str, list[tuple[float, ...]]] = {m: [] for m in methods}
    for run in range(args.runs):
        frames = make_sequence(1000 + run, args.frames, cam)
        for name, fn in methods.items():
            for rep in range(args.repeats):
                if hasattr(fn, "reset"):
                    fn.reset()
                for img, T, truth in frames:
                    t0 = time.perf_counter()
                    corners = fn(img)
                    times[name].append(time.perf_counter() - t0)
                    if rep == 0:
                        err = [
                            np.linalg.norm(corners[i] - truth[i], axis=1).max()
                            for i in IDS
                            if i in corners
                        ]
                        found = sum(i in corners for i in IDS)
                        cmax = max(err) if err else np.nan
                        stats[name].append((found, cmax, *pose_errors(corners, T, camera, tag_map)))
    report(times, stats, args, cam)


def report(
    times: dict[str, list[float]],
    stats: dict[str, list[tuple[float, ...]]],
    args: argparse.Namespace,
    cam: syn.PinholeCamera,
) -> None:
    n_frames = args.runs * args.frames
    print(
        f"{cam.width_px}x{cam.height_px}, f = {cam.K[0, 0]:.1f} px, plate with two "
        f"{TAG_SIZE_M * 100:.0f} cm tags {SPACING_M * 100:.0f} cm apart at ~1 m, noise 2 grey "
        f"levels, blur 0.6 px; {args.runs} runs x {args.frames} frames x {args.repeats} "
        f"repeats; cv2 threads {cv2.getNumThreads()}, pupil nthreads 1"
    )
    head = (
        f"{'method':30s} {'ms/frame':>9s} {'found':>7s} {'corner px':>10s} "
        f"{'pos mm':>7s} {'p95':>6s} {'rot deg':>8s} {'1-tag mm':>9s}"
    )
    print(head)
    print("-" * len(head))
    pupil_ms = 1e3 * float(np.median(times["pupil-apriltags"]))
    for name in times:
        ms = 1e3 * float(np.median(times[name]))
        a = np.array(stats[name], dtype=np.float64)
        found = f"{int(a[:, 0].sum())}/{2 * n_frames}"
        med = np.nanmedian(a, axis=0)
        p95 = np.nanpercentile(a[:, 2], 95)
        print(
            f"{name:30s} {ms:9.2f} {found:>7s} {med[1]:10.3f} {med[2]:7.3f} {p95:6.2f} "
            f"{med[3]:8.3f} {med[4]:9.3f}"
        )
    for name in ("ours, full frame", "ours, ROI tracking"):
        ratio = 1e3 * float(np.median(times[name])) / pupil_ms
        print(f"time ratio {name} / pupil-apriltags: {ratio:.2f}")
    print(
        "(corner px: median over frames of the worst corner; pos/rot: plate pose from all "
        "corners; 1-tag: IPPE pose of one tag)"
    )


if __name__ == "__main__":
    main()
