"""From a `CameraImage` message to what the detector reads: a grey array and a camera model."""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt

from bus_schemas import CameraImage, CameraIntrinsics
from components.vision.camera_model import CameraModel
from components.vision.errors import InvalidInput

_CHANNELS = {"rgb8": 3, "mono8": 1}


def grey_image_of(image: CameraImage) -> npt.NDArray[np.uint8]:
    """The image as a (height, width) uint8 grey array.

    Raises:
        InvalidInput: If the image has no pixels, an unknown encoding, or pixels whose dtype
            or shape do not match its encoding and declared size.
    """
    if image.pixels is None:
        raise InvalidInput("image has no pixels and is not marked dropped")
    channels = _CHANNELS.get(image.encoding)
    if channels is None:
        raise InvalidInput(f"unknown encoding {image.encoding!r}; expected {sorted(_CHANNELS)}")
    pixels = image.pixels.to_numpy()
    expected = (image.height_px, image.width_px, channels)
    shape = pixels.shape if pixels.ndim == 3 else (*pixels.shape, 1)
    if pixels.dtype != np.uint8 or shape != expected:
        raise InvalidInput(
            f"{image.encoding} pixels must be uint8 of shape {expected}, "
            f"got {pixels.dtype} of shape {pixels.shape}"
        )
    if channels == 1:
        return np.ascontiguousarray(pixels.reshape(expected[:2]))
    # OpenCV is typed as returning any Mat; a uint8 image converts to a uint8 image
    return np.asarray(cv2.cvtColor(np.ascontiguousarray(pixels), cv2.COLOR_RGB2GRAY), np.uint8)


def camera_model_of(intrinsics: CameraIntrinsics) -> CameraModel:
    """The camera model of the intrinsics an image carries (already in OpenCV's convention).

    Raises:
        InvalidInput: If the focal lengths are not positive or a value is not finite.
    """
    K = np.array(
        [
            [intrinsics.fx_px, 0.0, intrinsics.cx_px],
            [0.0, intrinsics.fy_px, intrinsics.cy_px],
            [0.0, 0.0, 1.0],
        ]
    )
    return CameraModel(K, np.asarray(intrinsics.distortion, dtype=np.float64))
