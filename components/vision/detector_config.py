"""Configuration of ``TagDetector``; validated at construction so a bad config fails at launch."""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2

from .edge_refinement import EdgeRefinementConfig
from .errors import InvalidConfig


@dataclass(frozen=True)
class TagDetectorConfig:
    """How tags are found, refined and accepted.

    Attributes:
        decimation: The full-frame quad search runs on the image downsampled by this integer
            factor (1..4); corners are then refined and codes read at full resolution.
        threshold_window_min_px: Smallest adaptive-threshold window of the quad search (odd,
            >= 3), in pixels of the searched image.
        threshold_window_max_px: Largest window (odd, >= min).
        threshold_window_step_px: Step between windows (>= 1); one window if min == max.
        refine_edges: Refine corners by line fits to the border edges (False: keep the
            quad-search corners, ~1 px error; only for comparison).
        decode_rejected: Also decode, at full resolution, quads the low-resolution search found
            but could not read (small tags in a decimated image).
        roi_tracking: Search only around the previous frame's tags, when ``detect`` is given a
            previous ``TrackingState``; falls back to the full frame when a tag is lost.
        roi_margin_ratio: Each side of a tag's bounding box grows by this fraction of its size.
        roi_margin_px: ... plus this many pixels.
        full_detection_period: With ROI tracking, search the full frame at least every this
            many frames (>= 1), to pick up tags that came into view.
        max_hamming: Largest accepted number of wrong bits (data and border).
        min_decision_margin: Smallest accepted mean |cell - threshold|, in grey levels.
        min_contrast: Smallest accepted white-margin minus black-border level, in grey levels.
        min_side_px: Candidates with a shorter side, in full-resolution pixels, are dropped.
        edges: Parameters of the edge refinement.
    """

    decimation: int = 2
    threshold_window_min_px: int = 3
    threshold_window_max_px: int = 13
    threshold_window_step_px: int = 10
    refine_edges: bool = True
    decode_rejected: bool = True
    roi_tracking: bool = True
    roi_margin_ratio: float = 0.5
    roi_margin_px: int = 8
    full_detection_period: int = 15
    max_hamming: int = 2
    min_decision_margin: float = 10.0
    min_contrast: float = 20.0
    min_side_px: float = 10.0
    edges: EdgeRefinementConfig = field(default_factory=EdgeRefinementConfig)

    def __post_init__(self) -> None:
        name = type(self).__name__
        checks = [
            ("decimation", 1 <= self.decimation <= 4, "an integer in 1..4"),
            (
                "threshold_window_min_px",
                self.threshold_window_min_px >= 3 and self.threshold_window_min_px % 2 == 1,
                "odd and >= 3",
            ),
            (
                "threshold_window_max_px",
                self.threshold_window_max_px >= self.threshold_window_min_px
                and self.threshold_window_max_px % 2 == 1,
                "odd and >= threshold_window_min_px",
            ),
            ("threshold_window_step_px", self.threshold_window_step_px >= 1, ">= 1"),
            ("roi_margin_ratio", self.roi_margin_ratio >= 0.0, ">= 0"),
            ("roi_margin_px", self.roi_margin_px >= 0, ">= 0"),
            ("full_detection_period", self.full_detection_period >= 1, ">= 1"),
            ("max_hamming", 0 <= self.max_hamming <= 5, "in 0..5"),
            ("min_decision_margin", self.min_decision_margin >= 0.0, ">= 0"),
            ("min_contrast", self.min_contrast >= 0.0, ">= 0"),
            ("min_side_px", self.min_side_px >= 4.0, ">= 4"),
        ]
        for fname, ok, expected in checks:
            if not ok:
                raise InvalidConfig(name, fname, getattr(self, fname), expected)

    def build_aruco_parameters(self) -> cv2.aruco.DetectorParameters:
        """cv2.aruco parameters of the quad search (no OpenCV corner refinement)."""
        p = cv2.aruco.DetectorParameters()
        p.adaptiveThreshWinSizeMin = self.threshold_window_min_px
        p.adaptiveThreshWinSizeMax = self.threshold_window_max_px
        p.adaptiveThreshWinSizeStep = self.threshold_window_step_px
        p.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_NONE
        return p
