"""AprilTag 36h11 detection: fast quad search with cv2.aruco, full-resolution refinement.

Pipeline of one frame:

1. Quad search with ``cv2.ArucoDetector`` (DICT_APRILTAG_36h11, no OpenCV corner refinement),
   either on the whole image downsampled by ``decimation`` or, with ROI tracking, at full
   resolution inside boxes around the previous frame's tags.
2. Corner refinement at full resolution by line fits to the black border's edges
   (``edge_refinement``; ~0.05 px, in OpenCV's pixel convention: no half-pixel shift).
3. Decoding at full resolution (``tag_decoding``): re-checks the search's codes, reads the quads
   it could not (small tags after decimation), and rejects weak or wrong codes.

The tracking state is an explicit value: ``detect(gray, previous)`` returns the next one, so the
same sequence of images and states gives the same observations, byte for byte.
"""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt

from .detector_config import TagDetectorConfig
from .edge_refinement import refine_corners
from .errors import InvalidInput
from .tag_decoding import decode_candidates
from .tag_tracking import (
    DetectionResult,
    TagObservation,
    TrackingState,
    compute_rois,
)

_Candidates = tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]  # (n, 4, 2), (n,) id or -1


def _validate_image(gray: npt.NDArray[np.uint8]) -> None:
    if not isinstance(gray, np.ndarray) or gray.dtype != np.uint8 or gray.ndim != 2:
        shape = getattr(gray, "shape", None)
        dtype = getattr(gray, "dtype", type(gray).__name__)
        raise InvalidInput(f"image must be a 2-D uint8 grey array, got {dtype} of shape {shape}")
    if min(gray.shape) < 16:
        raise InvalidInput(f"image too small for tag detection: {gray.shape}")


_MARGIN_SQUARE = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], dtype=np.float32)
_BORDER_IN_MARGIN = np.array([[[1, 1], [9, 1], [9, 9], [1, 9]]], dtype=np.float64)


def _with_inner_quads(candidates: _Candidates) -> _Candidates:
    """Add, for each unread quad, the black border it would hold if it were the white margin.

    An unread quad from the search is often the outline of the tag's white margin (10 x 10
    cells) rather than of its black border (8 x 8 cells); both hypotheses are decoded.
    """
    quads, labels = candidates
    unread = quads[labels < 0]
    if unread.shape[0] == 0:
        return candidates
    inner = [
        cv2.perspectiveTransform(
            _BORDER_IN_MARGIN,
            cv2.getPerspectiveTransform(_MARGIN_SQUARE, q.astype(np.float32)).astype(np.float64),
        )[0]
        for q in unread
    ]
    return (
        np.concatenate([quads, np.stack(inner)]),
        np.concatenate([labels, np.full(len(inner), -1, dtype=np.int64)]),
    )


def _clockwise(corners: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Reorder quads (n, 4, 2) to the clockwise-on-screen winding cv2.aruco uses."""
    b = np.roll(corners, -1, axis=1)
    area2 = np.sum(corners[..., 0] * b[..., 1] - b[..., 0] * corners[..., 1], axis=1)
    flipped = corners[:, [0, 3, 2, 1], :]
    return np.where((area2 < 0.0)[:, None, None], flipped, corners)


class TagDetector:
    """Detects AprilTag 36h11 tags in grey images; stateless between calls.

    Args:
        config: Detection parameters, validated when built.
    """

    def __init__(self, config: TagDetectorConfig | None = None) -> None:
        self.config = config if config is not None else TagDetectorConfig()
        dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
        self._aruco = cv2.aruco.ArucoDetector(dictionary, self.config.build_aruco_parameters())

    def detect(
        self, gray: npt.NDArray[np.uint8], previous: TrackingState | None = None
    ) -> DetectionResult:
        """Detect the tags of one image.

        Args:
            gray: Grey image (h, w) uint8, undistorted.
            previous: Tracking state returned for the previous frame of the same camera, or
                None (first frame, or tracking not wanted).

        Returns:
            Observations sorted by tag id then position, the next tracking state, and whether
            the whole frame was searched.

        Raises:
            InvalidInput: If ``gray`` is not a 2-D uint8 array.
        """
        _validate_image(gray)
        cfg = self.config
        image = gray.astype(np.float32)
        use_roi = (
            cfg.roi_tracking
            and previous is not None
            and len(previous.tracks) > 0
            and previous.frames_since_full + 1 < cfg.full_detection_period
        )
        if use_roi:
            assert previous is not None
            obs = self._finish(image, self._search_rois(gray, previous.tracks))
            found = {o.tag_id for o in obs}
            if all(t.tag_id in found for t in previous.tracks):
                state = TrackingState(obs, previous.frames_since_full + 1)
                return DetectionResult(obs, state, False)
        obs = self._finish(image, self._search_full(gray))
        return DetectionResult(obs, TrackingState(obs, 0), True)

    def _run_aruco(self, image: npt.NDArray[np.uint8], with_rejected: bool) -> _Candidates:
        corners, ids, rejected = self._aruco.detectMarkers(image)
        quads = [np.asarray(c, dtype=np.float64).reshape(4, 2) for c in corners]
        labels = [] if ids is None else [int(i) for i in np.asarray(ids).reshape(-1)]
        if with_rejected:
            quads += [np.asarray(c, dtype=np.float64).reshape(4, 2) for c in rejected]
            labels += [-1] * len(rejected)
        if not quads:
            return np.zeros((0, 4, 2)), np.zeros(0, dtype=np.int64)
        return np.stack(quads), np.array(labels, dtype=np.int64)

    def _search_full(self, gray: npt.NDArray[np.uint8]) -> _Candidates:
        f = self.config.decimation
        if f == 1:
            return self._run_aruco(gray, self.config.decode_rejected)
        h, w = gray.shape[0] // f * f, gray.shape[1] // f * f
        small = np.asarray(  # resizing keeps uint8, which OpenCV's typing does not say
            cv2.resize(gray[:h, :w], (w // f, h // f), interpolation=cv2.INTER_AREA), np.uint8
        )
        quads, labels = self._run_aruco(small, self.config.decode_rejected)
        return (quads + 0.5) * f - 0.5, labels  # pixel-centre convention at both scales

    def _search_rois(
        self, gray: npt.NDArray[np.uint8], tracks: tuple[TagObservation, ...]
    ) -> _Candidates:
        cfg = self.config
        boxes = compute_rois(tracks, cfg.roi_margin_ratio, cfg.roi_margin_px, gray.shape[:2])
        all_quads: list[npt.NDArray[np.float64]] = []
        all_labels: list[npt.NDArray[np.int64]] = []
        for x0, y0, x1, y1 in boxes:
            quads, labels = self._run_aruco(np.ascontiguousarray(gray[y0:y1, x0:x1]), True)
            all_quads.append(quads + np.array([x0, y0], dtype=np.float64))
            all_labels.append(labels)
        if not all_quads:
            return np.zeros((0, 4, 2)), np.zeros(0, dtype=np.int64)
        return np.concatenate(all_quads), np.concatenate(all_labels)

    def _finish(
        self, image: npt.NDArray[np.float32], candidates: _Candidates
    ) -> tuple[TagObservation, ...]:
        """Refine, decode, filter and de-duplicate candidates (full-resolution pixels)."""
        cfg = self.config
        if candidates[0].shape[0] == 0:
            return ()
        quads, labels = _with_inner_quads(candidates)
        quads = _clockwise(quads)
        sides = np.linalg.norm(np.roll(quads, -1, axis=1) - quads, axis=2).min(axis=1)
        keep = sides >= cfg.min_side_px
        quads, labels = quads[keep], labels[keep]
        if cfg.refine_edges and quads.shape[0] > 0:
            fit = refine_corners(image, quads, cfg.edges)
            quads, labels = fit.corners_px[fit.valid], labels[fit.valid]
        code = decode_candidates(image, quads)
        ok = (
            (code.hamming <= cfg.max_hamming)
            & (code.decision_margin >= cfg.min_decision_margin)
            & (code.contrast >= cfg.min_contrast)
            & ((labels < 0) | (labels == code.tag_id))
        )
        obs = [
            TagObservation(
                int(code.tag_id[i]),
                np.roll(quads[i], -int(code.rotation[i]), axis=0),
                int(code.hamming[i]),
                float(code.decision_margin[i]),
            )
            for i in np.flatnonzero(ok)
        ]
        return _deduplicate(obs)


def _deduplicate(obs: list[TagObservation]) -> tuple[TagObservation, ...]:
    """Keep one observation per physical tag (same id, overlapping), the best decoded one."""
    ranked = sorted(
        obs, key=lambda o: (o.hamming, -o.decision_margin, o.tag_id, tuple(o.corners_px.ravel()))
    )
    kept: list[TagObservation] = []
    for o in ranked:
        centre = o.corners_px.mean(axis=0)
        side = float(np.linalg.norm(o.corners_px[1] - o.corners_px[0]))
        if not any(
            k.tag_id == o.tag_id and np.linalg.norm(k.corners_px.mean(axis=0) - centre) < 0.5 * side
            for k in kept
        ):
            kept.append(o)
    return tuple(sorted(kept, key=lambda o: (o.tag_id, tuple(o.corners_px.mean(axis=0)))))
