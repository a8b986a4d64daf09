"""Vision library: AprilTag 36h11 detection, sub-pixel corners and tag / object poses.

Pure functions and frozen values only (no bus, no clock): ``TagDetector.detect`` takes an image
and the previous ``TrackingState`` and returns observations and the next state;
``estimate_object_poses`` turns observations into object poses with a ``TagMap``. Conventions:
pixels in OpenCV's convention (pixel centres at integers), camera frame = OpenCV optical frame
(x right, y down, z forward), transforms ``T_<to>_<from>`` as 4 x 4 float64 arrays in metres,
tag frame and corner order as documented in ``tag_map``.
"""

from __future__ import annotations

from .camera_model import CameraModel
from .detector_config import TagDetectorConfig
from .edge_refinement import EdgeFit, EdgeRefinementConfig, refine_corners
from .errors import InvalidConfig, InvalidInput, InvalidTagMap, UnknownObject, VisionError
from .pose_estimation import (
    ObjectPoseEstimate,
    PoseEstimatorConfig,
    TagPoseEstimate,
    estimate_object_pose,
    estimate_object_poses,
    estimate_tag_pose,
)
from .tag_decoding import DecodeResult, decode_candidates
from .tag_detector import TagDetector
from .tag_map import TagMap, TagPlacement, compute_tag_corners
from .tag_tracking import DetectionResult, TagObservation, TrackingState, compute_rois

__all__ = [
    "CameraModel",
    "DecodeResult",
    "DetectionResult",
    "EdgeFit",
    "EdgeRefinementConfig",
    "InvalidConfig",
    "InvalidInput",
    "InvalidTagMap",
    "ObjectPoseEstimate",
    "PoseEstimatorConfig",
    "TagDetector",
    "TagDetectorConfig",
    "TagMap",
    "TagObservation",
    "TagPlacement",
    "TagPoseEstimate",
    "TrackingState",
    "UnknownObject",
    "VisionError",
    "compute_rois",
    "compute_tag_corners",
    "decode_candidates",
    "estimate_object_pose",
    "estimate_object_poses",
    "estimate_tag_pose",
    "refine_corners",
]
