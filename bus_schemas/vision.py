"""Camera images and what the vision component sees in them."""

from __future__ import annotations

from bus_schemas.geometry import Pose
from bus_schemas.header import Header
from bus_schemas.ndarray import NDArray
from bus_schemas.record import Record


class CameraIntrinsics(Record, frozen=True):
    """Pinhole intrinsics in OpenCV's convention (pixel centres at integer coordinates).

    Attributes:
        fx_px, fy_px: Focal lengths.
        cx_px, cy_px: Principal point.
        distortion: OpenCV distortion coefficients (k1, k2, p1, p2, k3), empty for none.
    """

    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    distortion: tuple[float, ...] = ()


class CameraImage(Record, frozen=True, tag="vision.CameraImage/1"):
    """One camera frame. A dropped frame is still published, with `dropped` set and no pixels,
    so that consumers under the barrier always get one message per camera period.

    Attributes:
        camera: Camera name, e.g. ``head``.
        frame: The optical frame of the camera in the robot model.
        encoding: ``rgb8`` or ``mono8``.
        width_px, height_px: Image size.
        intrinsics: What the camera reports (may differ from the truth by a fault).
        pixels: (height, width, channels) uint8 array, or None when dropped.
    """

    header: Header
    camera: str
    frame: str
    encoding: str
    width_px: int
    height_px: int
    intrinsics: CameraIntrinsics
    pixels: NDArray | None = None
    dropped: bool = False


class TagDetection(Record, frozen=True):
    """One detected AprilTag: id and its 4 corners in pixels (OpenCV order and convention)."""

    tag_id: int
    corners_px: tuple[tuple[float, float], ...]
    decision_margin: float = 0.0


class TagDetections(Record, frozen=True, tag="vision.TagDetections/1"):
    """The tags found in one image, stamped with the image's stamp."""

    header: Header
    camera: str
    detections: tuple[TagDetection, ...] = ()
    unknown_ids: tuple[int, ...] = ()


class ObjectPose(Record, frozen=True):
    """A known object's pose in the camera's optical frame, with its quality figures."""

    name: str
    T_camera_object: Pose
    reprojection_rms_px: float
    n_tags: int
    tag_ids: tuple[int, ...] = ()


class ObjectPoses(Record, frozen=True, tag="vision.ObjectPoses/1"):
    """Object poses seen in one image; empty (explicitly) when nothing is seen.

    Attributes:
        camera: Camera name.
        frame: The camera's optical frame in the robot model.
        objects: One entry per object seen.
        image_dropped: True when the image itself was dropped.
    """

    header: Header
    camera: str
    frame: str
    objects: tuple[ObjectPose, ...] = ()
    image_dropped: bool = False
