"""The vision component: AprilTags and object poses in every camera image (DESIGN §8).

Event-driven: one step per `sim/image` message (the simulator publishes exactly one
`CameraImage` per camera period, a dropped frame included). For every image it publishes
`vision/tag_detections` and `vision/object_poses`, both stamped with the IMAGE's stamp, so a
consumer under the barrier (the controller, with its vision lag) always finds one result per
camera period; the result is explicitly empty when nothing is seen, when the frame was dropped
or when the image cannot be read. The ROI tracking state of the detector is part of the
component state, so a replay reproduces every detection.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from bus_schemas import (
    CameraImage,
    Event,
    Message,
    ObjectPose,
    ObjectPoses,
    Pose,
    TagDetection,
    TagDetections,
)
from components.runtime.contract import ComponentSpec, InputSpec, stamp
from components.scenario.for_component import scenario_for
from components.vision.detector_config import TagDetectorConfig
from components.vision.errors import InvalidInput
from components.vision.image_input import camera_model_of, grey_image_of
from components.vision.pose_estimation import (
    ObjectPoseEstimate,
    PoseEstimatorConfig,
    estimate_object_poses,
)
from components.vision.tag_detector import TagDetector
from components.vision.tag_map import TagMap, TagPlacement
from components.vision.tag_tracking import TagObservation, TrackingState


@dataclass(frozen=True)
class VisionComponentConfig:
    """Configuration of the vision component.

    Attributes:
        scenario: Path of the scenario file; its tags (`Scenario.tag_map()`) say which object
            carries which tag, of which size and where.
        detector: Tag detection parameters (decimation, ROI tracking, acceptance thresholds).
        pose: Object pose estimation parameters.
    """

    scenario: str
    detector: TagDetectorConfig = field(default_factory=TagDetectorConfig)
    pose: PoseEstimatorConfig = field(default_factory=PoseEstimatorConfig)


@dataclass(frozen=True)
class VisionState:
    """Everything that changes future outputs, plus counters.

    Attributes:
        tracking: Per camera name, the detector's tracking state after its last image.
        frames: Images processed (dropped ones included).
        dropped_frames: Images that arrived dropped (no pixels).
        invalid_frames: Images that could not be read (bad encoding, shape or intrinsics).
        unknown_detections: Detections of tag ids absent from the scenario's tag map.
        unknown_ids: The unknown ids seen so far, ascending (each one is reported once).
    """

    tracking: tuple[tuple[str, TrackingState], ...] = ()
    frames: int = 0
    dropped_frames: int = 0
    invalid_frames: int = 0
    unknown_detections: int = 0
    unknown_ids: tuple[int, ...] = ()

    def tracking_of(self, camera: str) -> TrackingState | None:
        """The tracking state of `camera`, or None before its first readable image."""
        return next((t for name, t in self.tracking if name == camera), None)

    def with_tracking(self, camera: str, tracking: TrackingState) -> VisionState:
        """A copy with the tracking state of `camera` replaced (cameras kept sorted)."""
        others = tuple((name, t) for name, t in self.tracking if name != camera)
        return replace(
            self, tracking=tuple(sorted((*others, (camera, tracking)), key=lambda item: item[0]))
        )


def build_tag_map(scenario_path: str) -> TagMap:
    """The vision tag map of a scenario file.

    Raises:
        ComponentError: If the scenario cannot be loaded.
    """
    scenario = scenario_for("vision", scenario_path, tasks=("deburring", "box_flip"))
    return TagMap(
        tuple(
            TagPlacement(p.tag_id, p.object_name, p.size_m, np.array(p.T_object_tag))
            for p in scenario.tag_map().values()
        )
    )


class VisionComponent:
    """AprilTag detection and object pose estimation, one step per camera image."""

    Config = VisionComponentConfig

    def __init__(self, config: VisionComponentConfig) -> None:
        """Build the detector and the tag map once (read-only afterwards).

        Raises:
            ComponentError: If the scenario cannot be loaded.
        """
        self.config = config
        self.tag_map = build_tag_map(config.scenario)
        self._detector = TagDetector(config.detector)
        self.spec = ComponentSpec(
            name="vision",
            inputs={"sim/image": InputSpec("async")},
            outputs={
                "vision/tag_detections": (TagDetections,),
                "vision/object_poses": (ObjectPoses,),
                "vision/event": (Event,),
            },
            period_ns=0,
        )

    def initial_state(self, seed: int) -> VisionState:
        del seed  # the vision draws no random numbers
        return VisionState()

    def step(
        self, state: VisionState, inbox: Sequence[Message], now_ns: int
    ) -> tuple[VisionState, list[Message]]:
        """Process every image of the inbox, in order (normally exactly one)."""
        del now_ns  # outputs carry the image's own stamp
        outputs: list[Message] = []
        for message in inbox:
            if isinstance(message, CameraImage):
                state, produced = self._process(state, message)
                outputs.extend(produced)
        return state, outputs

    def _process(self, state: VisionState, image: CameraImage) -> tuple[VisionState, list[Message]]:
        state = replace(state, frames=state.frames + 1)
        if image.dropped:
            state = replace(state, dropped_frames=state.dropped_frames + 1)
            return state, _empty_results(image, dropped=True)
        try:
            grey = grey_image_of(image)
            camera = camera_model_of(image.intrinsics)
        except InvalidInput as exc:
            event = Event(
                header=stamp(image.header.stamp_ns),
                kind="invalid_image",
                message=f"camera {image.camera!r}: {exc}",
                values={"invalid_frames": float(state.invalid_frames + 1)},
            )
            state = replace(state, invalid_frames=state.invalid_frames + 1)
            return state, [*_empty_results(image, dropped=False), event]
        result = self._detector.detect(grey, state.tracking_of(image.camera))
        state = state.with_tracking(image.camera, result.tracking)
        estimates = estimate_object_poses(
            result.observations, self.tag_map, camera, self.config.pose
        )
        state, unknown, events = self._count_unknown(state, result.observations, image)
        return state, [
            _tag_detections(image, result.observations, unknown),
            _object_poses(image, estimates),
            *events,
        ]

    def _count_unknown(
        self, state: VisionState, observations: tuple[TagObservation, ...], image: CameraImage
    ) -> tuple[VisionState, tuple[int, ...], list[Message]]:
        """Unknown ids of this image; an Event the first time each one is seen."""
        unknown = [o.tag_id for o in observations if o.tag_id not in self.tag_map]
        if not unknown:
            return state, (), []
        ids = tuple(sorted(set(unknown)))
        count = state.unknown_detections + len(unknown)
        new = [i for i in ids if i not in state.unknown_ids]
        events: list[Message] = [
            Event(
                header=stamp(image.header.stamp_ns),
                kind="unknown_tag",
                message=f"camera {image.camera!r}: tag {i} is not in the scenario's tag map",
                values={"tag_id": float(i), "unknown_detections": float(count)},
            )
            for i in new
        ]
        known = tuple(sorted({*state.unknown_ids, *ids}))
        return replace(state, unknown_detections=count, unknown_ids=known), ids, events


def _empty_results(image: CameraImage, dropped: bool) -> list[Message]:
    header = stamp(image.header.stamp_ns)
    return [
        TagDetections(header=header, camera=image.camera),
        ObjectPoses(header=header, camera=image.camera, frame=image.frame, image_dropped=dropped),
    ]


def _tag_detections(
    image: CameraImage, observations: tuple[TagObservation, ...], unknown: tuple[int, ...]
) -> TagDetections:
    detections = tuple(
        TagDetection(
            tag_id=o.tag_id,
            corners_px=tuple((float(x), float(y)) for x, y in o.corners_px),
            decision_margin=float(o.decision_margin),
        )
        for o in observations
    )
    return TagDetections(
        header=stamp(image.header.stamp_ns),
        camera=image.camera,
        detections=detections,
        unknown_ids=unknown,
    )


def _object_poses(image: CameraImage, estimates: tuple[ObjectPoseEstimate, ...]) -> ObjectPoses:
    objects = tuple(
        ObjectPose(
            name=e.object_name,
            T_camera_object=Pose.from_matrix(e.T_cam_object),
            reprojection_rms_px=float(e.reprojection_rms_px),
            n_tags=int(e.n_tags),
            tag_ids=tuple(int(i) for i in e.tag_ids),
        )
        for e in estimates
    )
    return ObjectPoses(
        header=stamp(image.header.stamp_ns), camera=image.camera, frame=image.frame, objects=objects
    )
