"""The head camera: its pinhole, its (decimated, compressed) images and the detected tags.

Rerun puts pixel centres at half-integers, OpenCV (our convention on the bus) at integers:
principal point and tag corners are shifted by +0.5 px when logged.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import rerun as rr

from bus_schemas import CameraImage, CameraIntrinsics, TagDetections
from components.viz.options import SinkOptions

CAMERAS = "world/camera"
_COLOR_MODELS: dict[str, Literal["RGB", "L"]] = {"rgb8": "RGB", "mono8": "L"}
TAG_STRIP_COLOR = (40, 230, 40, 255)


def camera_entity(camera: str) -> str:
    return f"{CAMERAS}/{camera}"


def pinhole(msg: CameraImage) -> rr.Pinhole:
    """The camera's pinhole in Rerun's pixel convention, optical frame x right, y down."""
    k = msg.intrinsics
    return rr.Pinhole(
        image_from_camera=[[k.fx_px, 0.0, k.cx_px + 0.5], [0.0, k.fy_px, k.cy_px + 0.5], [0, 0, 1]],
        resolution=[msg.width_px, msg.height_px],
        camera_xyz=rr.ViewCoordinates.RDF,
        image_plane_distance=0.25,
    )


def image_archetype(msg: CameraImage, options: SinkOptions) -> rr.AsComponents | None:
    """The image to log, or None (dropped frame, no pixels, unknown encoding)."""
    if msg.dropped or msg.pixels is None or msg.encoding not in _COLOR_MODELS:
        return None
    pixels = np.ascontiguousarray(msg.pixels.to_numpy())
    image = rr.Image(pixels, color_model=_COLOR_MODELS[msg.encoding])
    if options.jpeg_quality is not None:
        return image.compress(jpeg_quality=options.jpeg_quality)
    return image


class CameraLog:
    """Per-camera bookkeeping: the last pinhole sent and the image decimation counter."""

    def __init__(self, options: SinkOptions) -> None:
        self.options = options
        self._intrinsics: dict[str, tuple[CameraIntrinsics, int, int]] = {}
        self._count: dict[str, int] = {}

    def image(self, stream: rr.RecordingStream, msg: CameraImage) -> bool:
        """Log the pinhole (when it changes) and every Nth image. True if pixels were logged."""
        entity = camera_entity(msg.camera)
        key = (msg.intrinsics, msg.width_px, msg.height_px)
        if self._intrinsics.get(msg.camera) != key:
            stream.log(entity, pinhole(msg))
            self._intrinsics[msg.camera] = key
        if not self.options.images or msg.dropped or msg.pixels is None:
            return False
        count = self._count.get(msg.camera, 0)
        self._count[msg.camera] = count + 1
        if count % self.options.image_every:
            return False
        archetype = image_archetype(msg, self.options)
        if archetype is None:
            return False
        stream.log(f"{entity}/image", archetype)
        return True


def log_tag_detections(stream: rr.RecordingStream, msg: TagDetections) -> None:
    """Each detected tag as a closed outline with its id (an empty set clears the last one)."""
    strips = []
    for det in msg.detections:
        corners = np.asarray(det.corners_px, dtype=np.float64) + 0.5
        strips.append(np.vstack([corners, corners[:1]]))
    stream.log(
        f"{camera_entity(msg.camera)}/tags",
        rr.LineStrips2D(
            strips,
            colors=[TAG_STRIP_COLOR] * len(strips),
            labels=[f"tag {d.tag_id}" for d in msg.detections],
            radii=[1.5] * len(strips),
        ),
    )
