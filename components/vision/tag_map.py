"""Where the AprilTags are: each tag's id, black-border size and pose on its object.

Tag frame convention (the one cv2.aruco and ``SOLVEPNP_IPPE_SQUARE`` use): origin at the tag
centre, x to the right and y up in the tag image, z out of the tag face towards the viewer.
The size is the edge length of the tag's outer *black* border (the square cv2.aruco returns
corners for), not of the white margin around it. Corners are ordered as cv2.aruco returns them:
top-left, top-right, bottom-right, bottom-left of the marker image, i.e. in the tag frame

    (-s/2, +s/2, 0), (+s/2, +s/2, 0), (+s/2, -s/2, 0), (-s/2, -s/2, 0)   with s = size_m.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from .errors import InvalidTagMap, UnknownObject
from .rigid import is_rigid


def compute_tag_corners(size_m: float) -> npt.NDArray[np.float64]:
    """Black-border corners of a tag in its own frame, cv2.aruco order; (4, 3) in metres."""
    h = size_m / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


@dataclass(frozen=True)
class TagPlacement:
    """One tag fixed on one object.

    Attributes:
        tag_id: AprilTag 36h11 id, 0..586.
        object_name: Name of the object carrying the tag.
        size_m: Edge length of the outer black border, in metres (> 0).
        T_object_tag: Pose of the tag frame in the object frame (4, 4), metres.
    """

    tag_id: int
    object_name: str
    size_m: float
    T_object_tag: npt.NDArray[np.float64]  # (4, 4)

    def __post_init__(self) -> None:
        T = np.array(self.T_object_tag, dtype=np.float64)
        if not 0 <= self.tag_id <= 586:
            raise InvalidTagMap("id must be in 0..586 (AprilTag 36h11)", self.tag_id)
        if not self.object_name:
            raise InvalidTagMap("object_name must not be empty", self.tag_id)
        if not (np.isfinite(self.size_m) and self.size_m > 0.0):
            raise InvalidTagMap(f"size_m must be positive, got {self.size_m}", self.tag_id)
        if not is_rigid(T):
            raise InvalidTagMap(f"T_object_tag is not a proper rigid transform:\n{T}", self.tag_id)
        T.setflags(write=False)
        object.__setattr__(self, "T_object_tag", T)

    def corners_in_object(self) -> npt.NDArray[np.float64]:
        """Black-border corners in the object frame, cv2.aruco order; (4, 3) in metres."""
        c = compute_tag_corners(self.size_m)
        return c @ self.T_object_tag[:3, :3].T + self.T_object_tag[:3, 3]


@dataclass(frozen=True)
class TagMap:
    """All known tag placements, looked up by tag id or by object.

    Raises:
        InvalidTagMap: If two placements share a tag id.
    """

    placements: tuple[TagPlacement, ...]
    _by_id: dict[int, TagPlacement] = field(init=False, repr=False, compare=False)
    _by_object: dict[str, tuple[TagPlacement, ...]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        placements = tuple(self.placements)
        by_id: dict[int, TagPlacement] = {}
        by_object: dict[str, list[TagPlacement]] = {}
        for p in placements:
            if p.tag_id in by_id:
                other = by_id[p.tag_id].object_name
                raise InvalidTagMap(
                    f"id used twice (objects {other!r} and {p.object_name!r})", p.tag_id
                )
            by_id[p.tag_id] = p
            by_object.setdefault(p.object_name, []).append(p)
        object.__setattr__(self, "placements", placements)
        object.__setattr__(self, "_by_id", by_id)
        object.__setattr__(self, "_by_object", {k: tuple(v) for k, v in by_object.items()})

    @classmethod
    def from_placements(cls, placements: Iterable[TagPlacement]) -> TagMap:
        """Build a map from any iterable of placements."""
        return cls(tuple(placements))

    @property
    def object_names(self) -> tuple[str, ...]:
        """Objects carrying at least one tag, in first-placement order."""
        return tuple(self._by_object)

    def get(self, tag_id: int) -> TagPlacement | None:
        """The placement of ``tag_id``, or None for an unknown tag."""
        return self._by_id.get(tag_id)

    def __contains__(self, tag_id: object) -> bool:
        return tag_id in self._by_id

    def tags_of(self, object_name: str) -> tuple[TagPlacement, ...]:
        """Placements on ``object_name``.

        Raises:
            UnknownObject: If no tag is placed on that object.
        """
        try:
            return self._by_object[object_name]
        except KeyError:
            raise UnknownObject(object_name, self.object_names) from None
