"""Detected tags and the explicit tracking state carried from one frame to the next."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt


@dataclass(frozen=True)
class TagObservation:
    """One AprilTag 36h11 seen in one image.

    Attributes:
        tag_id: Decoded id (may be absent from the tag map: callers ignore or count those).
        corners_px: Black-border corners (4, 2) in pixels, OpenCV convention (pixel centres at
            integer coordinates), cv2.aruco order: top-left, top-right, bottom-right,
            bottom-left of the marker image.
        hamming: Number of wrong bits in the decoded code and border.
        decision_margin: Mean |cell intensity - threshold| of the data cells, grey levels.
    """

    tag_id: int
    corners_px: npt.NDArray[np.float64]  # (4, 2)
    hamming: int = 0
    decision_margin: float = 0.0

    def __post_init__(self) -> None:
        c = np.array(self.corners_px, dtype=np.float64).reshape(4, 2)
        c.setflags(write=False)
        object.__setattr__(self, "corners_px", c)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, TagObservation):
            return NotImplemented
        return (self.tag_id, self.hamming, self.decision_margin) == (
            other.tag_id,
            other.hamming,
            other.decision_margin,
        ) and np.array_equal(self.corners_px, other.corners_px)

    def __hash__(self) -> int:
        return hash((self.tag_id, self.corners_px.tobytes()))


@dataclass(frozen=True)
class TrackingState:
    """What ``TagDetector.detect`` remembers between frames; a value, never hidden state.

    Attributes:
        tracks: The observations of the previous frame, searched for first.
        frames_since_full: Frames since the last full-frame search (0 on that frame).
    """

    tracks: tuple[TagObservation, ...] = ()
    frames_since_full: int = 0


class DetectionResult(NamedTuple):
    """Output of one ``detect`` call."""

    observations: tuple[TagObservation, ...]
    tracking: TrackingState
    full_frame: bool  # whether this frame searched the whole image


Box = tuple[int, int, int, int]  # x0, y0, x1, y1 (exclusive), pixels


def compute_rois(
    tracks: tuple[TagObservation, ...],
    margin_ratio: float,
    margin_px: int,
    shape: tuple[int, int],
) -> list[Box]:
    """Regions of interest around previous tags, grown and merged where they overlap.

    Args:
        tracks: Previous observations.
        margin_ratio: Growth of each side, as a fraction of the tag's bounding-box size.
        margin_px: Extra growth of each side, in pixels.
        shape: Image (height, width), in pixels.

    Returns:
        Disjoint boxes clipped to the image, sorted.
    """
    h, w = shape
    boxes: list[Box] = []
    for t in tracks:
        lo = t.corners_px.min(axis=0)
        hi = t.corners_px.max(axis=0)
        grow = margin_ratio * float((hi - lo).max()) + margin_px
        boxes.append(
            (
                max(0, int(np.floor(lo[0] - grow))),
                max(0, int(np.floor(lo[1] - grow))),
                min(w, int(np.ceil(hi[0] + grow)) + 1),
                min(h, int(np.ceil(hi[1] + grow)) + 1),
            )
        )
    return _merge(boxes)


def _merge(boxes: list[Box]) -> list[Box]:
    merged = sorted(b for b in boxes if b[2] > b[0] and b[3] > b[1])
    changed = True
    while changed:
        changed = False
        out: list[Box] = []
        for b in merged:
            for i, o in enumerate(out):
                if b[0] < o[2] and o[0] < b[2] and b[1] < o[3] and o[1] < b[3]:
                    out[i] = (min(b[0], o[0]), min(b[1], o[1]), max(b[2], o[2]), max(b[3], o[3]))
                    changed = True
                    break
            else:
                out.append(b)
        merged = sorted(out)
    return merged
