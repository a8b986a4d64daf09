"""The ground truth of the last moments, by stamp: what vision's measurements are drawn against.

Vision publishes an image's measurements after the truth of the same instant (the recorder
keeps arrival order), so the truth at an image's stamp is almost always known when its
measurements arrive; otherwise the latest earlier truth is used.
"""

from __future__ import annotations

import bisect
from collections import deque

import numpy as np
import numpy.typing as npt

from bus_schemas import GroundTruth, NamedPose

CAMERA_PREFIX = "camera:"


def camera_object(camera: str) -> str:
    """The ground-truth name of a camera's optical frame, e.g. ``camera:head``."""
    return f"{CAMERA_PREFIX}{camera}"


class TruthHistory:
    """World poses of the ground truth's objects over the last `keep` truth messages."""

    def __init__(self, keep: int = 400) -> None:
        self._stamps: deque[int] = deque()
        self._objects: dict[int, tuple[NamedPose, ...]] = {}
        self._keep = keep

    def add(self, msg: GroundTruth) -> None:
        """Remember the message's world poses (kept unconverted until asked for)."""
        stamp = msg.header.stamp_ns
        if self._stamps and stamp <= self._stamps[-1]:
            if stamp in self._objects:
                self._objects[stamp] = msg.objects
            return  # out of order: keep the history sorted
        self._stamps.append(stamp)
        self._objects[stamp] = msg.objects
        while len(self._stamps) > self._keep:
            del self._objects[self._stamps.popleft()]

    def _at_or_before(self, stamp_ns: int) -> int | None:
        if not self._stamps:
            return None
        i = bisect.bisect_right(self._stamps, stamp_ns)
        return self._stamps[i - 1] if i > 0 else self._stamps[0]

    def pose(self, name: str, stamp_ns: int) -> npt.NDArray[np.float64] | None:
        """T_world_<name> (4x4) at `stamp_ns`, or at the latest earlier truth; None if unknown."""
        stamp = self._at_or_before(stamp_ns)
        if stamp is None:
            return None
        for named in self._objects[stamp]:
            if named.name == name and named.frame == "world":
                return named.pose.matrix()
        return None
