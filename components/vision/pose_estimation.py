"""Tag and object poses in the camera frame from detected tag corners.

Camera frame: OpenCV optical frame (x right, y down, z forward), metres. A single tag's pose
comes from ``SOLVEPNP_IPPE_SQUARE`` (the better of its two solutions). An object's pose comes
from all corners of its visible tags in one PnP: every IPPE solution of every tag proposes an
object pose (and, with several tags, the same pose refined on every corner); the proposal that
most tags agree with (per-tag RMS reprojection error below a threshold) wins;
Levenberg-Marquardt (``solvePnPRefineLM``) then refines it on the corners of the agreeing tags,
and tags are re-classified once against the refined pose. Tags that do not
agree (wrong placement, bad corners, a half-occluded tag) are reported as rejected.

A pose that rests on ONE tag is not reported when that tag's corners fit no square well
(`PoseEstimatorConfig.max_single_tag_reprojection_px`: a corner a few pixels off, e.g. partly
hidden) or when its two IPPE solutions fit them about equally well
(`PoseEstimatorConfig.max_single_tag_ambiguity`): either way a few pixels decide between two
poses some 60° apart, and no other tag can tell which is right. A missing pose is a lost
measurement; a flipped one is a wrong one, which a controller drives hard.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

from .camera_model import CameraModel
from .errors import InvalidConfig, InvalidInput
from .rigid import from_rvec_tvec, invert, to_rvec_tvec
from .tag_map import TagMap, TagPlacement, compute_tag_corners
from .tag_tracking import TagObservation


@dataclass(frozen=True)
class PoseEstimatorConfig:
    """Parameters of object pose estimation.

    Attributes:
        max_tag_reprojection_px: A tag agrees with an object pose when the RMS reprojection
            error of its four corners is at most this, in pixels.
        refine_max_iterations: Iteration bound of the Levenberg-Marquardt refinement.
        max_single_tag_reprojection_px: A pose from one agreeing tag is dropped when that
            tag's RMS reprojection error exceeds this, in pixels (its four corners leave two
            residual degrees of freedom: clean corners fit to ~0.1 px). In two recorded box
            flip runs every flipped table pose (7 of ~1800 tag views, 58-65° off) had
            0.6-1.0 px, with one corner 3-5 px off; correct ones 0.05 px median, 0.12 p90.
        max_single_tag_ambiguity: A pose from one agreeing tag is dropped when the tag's
            `TagPoseEstimate.ambiguity` (best / second IPPE error) exceeds this, in (0, 1];
            1 keeps every pose (the flipped poses above: 0.57-0.91).
    """

    max_tag_reprojection_px: float = 1.5
    refine_max_iterations: int = 30
    max_single_tag_reprojection_px: float = 0.3
    max_single_tag_ambiguity: float = 0.6

    def __post_init__(self) -> None:
        name = type(self).__name__
        if not self.max_tag_reprojection_px > 0.0:
            raise InvalidConfig(
                name, "max_tag_reprojection_px", self.max_tag_reprojection_px, "> 0"
            )
        if self.refine_max_iterations < 1:
            raise InvalidConfig(name, "refine_max_iterations", self.refine_max_iterations, ">= 1")
        if not self.max_single_tag_reprojection_px > 0.0:
            raise InvalidConfig(
                name, "max_single_tag_reprojection_px", self.max_single_tag_reprojection_px, "> 0"
            )
        if not 0.0 < self.max_single_tag_ambiguity <= 1.0:
            raise InvalidConfig(
                name, "max_single_tag_ambiguity", self.max_single_tag_ambiguity, "in (0, 1]"
            )


@dataclass(frozen=True)
class TagPoseEstimate:
    """Pose of one tag in the camera frame.

    Attributes:
        tag_id: The tag's id.
        T_cam_tag: Tag frame in the camera frame (4, 4), metres.
        reprojection_rms_px: RMS reprojection error of the four corners, pixels.
        ambiguity: Ratio of the best to the second IPPE solution's reprojection error, in
            [0, 1]; near 1 the tag's orientation is ambiguous (small or fronto-parallel tag).
    """

    tag_id: int
    T_cam_tag: npt.NDArray[np.float64]  # (4, 4)
    reprojection_rms_px: float
    ambiguity: float


@dataclass(frozen=True)
class ObjectPoseEstimate:
    """Pose of one object in the camera frame from its visible tags.

    Attributes:
        object_name: The object's name in the tag map.
        T_cam_object: Object frame in the camera frame (4, 4), metres.
        reprojection_rms_px: RMS reprojection error over the corners of the tags used, pixels.
        n_tags: Number of tags used.
        tag_ids: Ids of the tags used, ascending.
        rejected_tag_ids: Ids of the object's detected tags that disagreed, ascending.
    """

    object_name: str
    T_cam_object: npt.NDArray[np.float64]  # (4, 4)
    reprojection_rms_px: float
    n_tags: int
    tag_ids: tuple[int, ...]
    rejected_tag_ids: tuple[int, ...] = ()


def _ippe_solutions(
    corners_px: npt.NDArray[np.float64], size_m: float, camera: CameraModel
) -> list[tuple[npt.NDArray[np.float64], float]]:
    """Both IPPE-square solutions (T_cam_tag (4, 4), RMS error px), best first."""
    obj = compute_tag_corners(size_m)
    n, rvecs, tvecs, errs = cv2.solvePnPGeneric(
        obj,
        corners_px.reshape(4, 1, 2),
        camera.K,
        camera.dist_coeffs,
        flags=cv2.SOLVEPNP_IPPE_SQUARE,
    )
    sols = [
        (from_rvec_tvec(rvecs[i], tvecs[i]), float(np.asarray(errs).reshape(-1)[i]))
        for i in range(n)
    ]
    return sorted(sols, key=lambda s: s[1])


def _ambiguity(sols: list[tuple[npt.NDArray[np.float64], float]]) -> float:
    """Best / second IPPE reprojection error (0 with one solution or a perfect second)."""
    return sols[0][1] / sols[1][1] if len(sols) > 1 and sols[1][1] > 0.0 else 0.0


def _single_tag_is_clear(
    sols: list[tuple[npt.NDArray[np.float64], float]], cfg: PoseEstimatorConfig
) -> bool:
    """Whether one tag's IPPE solutions (best first) pick its pose beyond doubt."""
    return (
        sols[0][1] <= cfg.max_single_tag_reprojection_px
        and _ambiguity(sols) <= cfg.max_single_tag_ambiguity
    )


def estimate_tag_pose(
    observation: TagObservation, size_m: float, camera: CameraModel
) -> TagPoseEstimate:
    """Estimate one tag's pose with IPPE-square.

    Args:
        observation: The tag's corners, in pixels, cv2.aruco order.
        size_m: Edge length of the tag's black border, in metres.
        camera: Intrinsics of the image.

    Returns:
        The best of the two IPPE solutions, its reprojection error and ambiguity ratio.

    Raises:
        InvalidInput: If ``size_m`` is not positive or the solver finds no solution.
    """
    if not size_m > 0.0:
        raise InvalidInput(f"tag {observation.tag_id}: size_m must be positive, got {size_m}")
    sols = _ippe_solutions(observation.corners_px, size_m, camera)
    if not sols:
        raise InvalidInput(f"tag {observation.tag_id}: IPPE found no pose for its corners")
    return TagPoseEstimate(observation.tag_id, sols[0][0], sols[0][1], _ambiguity(sols))


def _per_tag_rms(
    T_cam_obj: npt.NDArray[np.float64],
    obj_pts: npt.NDArray[np.float64],
    img_pts: npt.NDArray[np.float64],
    camera: CameraModel,
) -> npt.NDArray[np.float64]:
    """RMS reprojection error (k,) of each tag's four corners (obj_pts (4k, 3))."""
    rvec, tvec = to_rvec_tvec(T_cam_obj)
    proj = cv2.projectPoints(obj_pts, rvec, tvec, camera.K, camera.dist_coeffs)[0].reshape(-1, 2)
    sq = np.sum((proj - img_pts) ** 2, axis=1).reshape(-1, 4)
    return np.sqrt(sq.mean(axis=1))


def _consensus(
    proposals: list[npt.NDArray[np.float64]],
    obj_pts: npt.NDArray[np.float64],
    img_pts: npt.NDArray[np.float64],
    camera: CameraModel,
    threshold_px: float,
) -> npt.NDArray[np.float64]:
    """The proposal with most agreeing tags, then the smallest error of those; (4, 4)."""
    best_key: tuple[int, float] | None = None
    best = proposals[0]
    for T in proposals:
        rms = _per_tag_rms(T, obj_pts, img_pts, camera)
        inl = rms <= threshold_px
        key = (-int(inl.sum()), float(np.sum(rms[inl] ** 2)) if inl.any() else float(rms.min()))
        if best_key is None or key < best_key:
            best_key, best = key, T
    return best


def _refine(
    T: npt.NDArray[np.float64],
    obj_pts: npt.NDArray[np.float64],
    img_pts: npt.NDArray[np.float64],
    camera: CameraModel,
    max_iterations: int,
) -> npt.NDArray[np.float64]:
    rvec, tvec = to_rvec_tvec(T)
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, max_iterations, 1e-12)
    rvec, tvec = cv2.solvePnPRefineLM(
        obj_pts.reshape(-1, 1, 3),
        img_pts.reshape(-1, 1, 2),
        camera.K,
        camera.dist_coeffs,
        rvec,
        tvec,
        criteria,
    )
    return from_rvec_tvec(rvec, tvec)


def estimate_object_pose(
    observations: Sequence[TagObservation],
    placements: Sequence[TagPlacement],
    camera: CameraModel,
    config: PoseEstimatorConfig | None = None,
) -> ObjectPoseEstimate | None:
    """Estimate one object's pose from all corners of its visible tags in one PnP.

    Args:
        observations: Detected tags (any ids; those not in ``placements`` are ignored).
        placements: The object's tag placements (one object).
        camera: Intrinsics of the image.
        config: Thresholds; defaults if None.

    Returns:
        The pose, or None when none of the object's tags is seen or none agrees, or when it
        rests on one tag that does not pick it beyond doubt (see the module docstring).
    """
    cfg = config if config is not None else PoseEstimatorConfig()
    by_id = {p.tag_id: p for p in placements}
    seen = sorted(
        (o for o in observations if o.tag_id in by_id),
        key=lambda o: (o.tag_id, tuple(o.corners_px.ravel())),
    )
    if not seen:
        return None
    obj_pts = np.concatenate([by_id[o.tag_id].corners_in_object() for o in seen])  # (4k, 3)
    img_pts = np.concatenate([o.corners_px for o in seen])  # (4k, 2)
    ippe = [_ippe_solutions(o.corners_px, by_id[o.tag_id].size_m, camera) for o in seen]
    proposals = [
        T_cam_tag @ invert(by_id[o.tag_id].T_object_tag)
        for o, sols in zip(seen, ippe, strict=True)
        for T_cam_tag, _ in sols
    ]
    if not proposals:
        return None
    if len(seen) > 1:
        # One small tag's orientation is loose (IPPE on ~30 px): projected from it, a tag
        # 15 cm away can be 10 px off although both are right. So each proposal is also
        # refined on every corner first; a tag that really disagrees (wrong placement, bad
        # corners) keeps the joint fit poor, and the unrefined proposals still win then.
        proposals += [
            _refine(T, obj_pts, img_pts, camera, cfg.refine_max_iterations) for T in proposals
        ]
    T = _consensus(proposals, obj_pts, img_pts, camera, cfg.max_tag_reprojection_px)
    inliers = _per_tag_rms(T, obj_pts, img_pts, camera) <= cfg.max_tag_reprojection_px
    for _ in range(2):
        if not inliers.any():
            return None
        mask = np.repeat(inliers, 4)
        T = _refine(T, obj_pts[mask], img_pts[mask], camera, cfg.refine_max_iterations)
        rms = _per_tag_rms(T, obj_pts, img_pts, camera)
        new_inliers = rms <= cfg.max_tag_reprojection_px
        if np.array_equal(new_inliers, inliers):
            break
        inliers = new_inliers
    if not inliers.any():
        return None
    if inliers.sum() == 1 and not _single_tag_is_clear(ippe[int(np.argmax(inliers))], cfg):
        return None
    used = tuple(o.tag_id for o, ok in zip(seen, inliers, strict=True) if ok)
    rejected = tuple(o.tag_id for o, ok in zip(seen, inliers, strict=True) if not ok)
    total_rms = float(np.sqrt(np.mean(rms[inliers] ** 2)))
    return ObjectPoseEstimate(placements[0].object_name, T, total_rms, len(used), used, rejected)


def estimate_object_poses(
    observations: Sequence[TagObservation],
    tag_map: TagMap,
    camera: CameraModel,
    config: PoseEstimatorConfig | None = None,
) -> tuple[ObjectPoseEstimate, ...]:
    """Estimate the pose of every object of ``tag_map`` with at least one agreeing tag.

    Args:
        observations: Detected tags; ids absent from the map are ignored.
        tag_map: Tag placements of all objects.
        camera: Intrinsics of the image.
        config: Thresholds; defaults if None.

    Returns:
        One estimate per seen object, in the map's object order.
    """
    out = []
    for name in tag_map.object_names:
        est = estimate_object_pose(observations, tag_map.tags_of(name), camera, config)
        if est is not None:
            out.append(est)
    return tuple(out)
