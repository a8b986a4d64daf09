"""Pinhole camera intrinsics in the OpenCV convention, validated once."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from .errors import InvalidInput

_DIST_SIZES = (4, 5, 8, 12, 14)  # lengths OpenCV accepts for distortion coefficients


@dataclass(frozen=True)
class CameraModel:
    """Intrinsics of a camera whose images the vision library reads.

    Pixel convention is OpenCV's: the centre of pixel (col, row) is at (col, row). A simulator
    whose principal point is given in the "pixel corner" convention must pass c - 0.5. The camera
    frame is the OpenCV optical frame: x right, y down, z forward, in metres.

    Attributes:
        K: Camera matrix (3, 3), [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], in pixels.
        dist_coeffs: OpenCV distortion coefficients (n,), n in {0, 4, 5, 8, 12, 14}. Corner
            refinement fits straight edges, so images should be (nearly) undistorted.
    """

    K: npt.NDArray[np.float64]  # (3, 3)
    dist_coeffs: npt.NDArray[np.float64] = field(
        default_factory=lambda: np.zeros(0, dtype=np.float64)
    )  # (n,)

    def __post_init__(self) -> None:
        K = np.asarray(self.K, dtype=np.float64)
        if K.shape != (3, 3) or not np.all(np.isfinite(K)):
            raise InvalidInput(f"camera matrix K must be a finite 3x3 array, got shape {K.shape}")
        if K[0, 0] <= 0.0 or K[1, 1] <= 0.0:
            raise InvalidInput(f"focal lengths must be positive, got fx={K[0, 0]}, fy={K[1, 1]}")
        if not np.allclose(K[2], [0.0, 0.0, 1.0]) or K[1, 0] != 0.0:
            raise InvalidInput(f"K must be upper triangular with last row (0, 0, 1), got {K}")
        dist = np.asarray(self.dist_coeffs, dtype=np.float64).reshape(-1)
        if dist.size not in (0, *_DIST_SIZES) or not np.all(np.isfinite(dist)):
            raise InvalidInput(
                f"dist_coeffs must be finite with length in {(0, *_DIST_SIZES)}, got {dist.size}"
            )
        K.setflags(write=False)
        dist.setflags(write=False)
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "dist_coeffs", dist)

    @classmethod
    def from_intrinsics(cls, fx_px: float, fy_px: float, cx_px: float, cy_px: float) -> CameraModel:
        """Build a distortion-free camera from focal lengths and principal point, in pixels."""
        return cls(np.array([[fx_px, 0.0, cx_px], [0.0, fy_px, cy_px], [0.0, 0.0, 1.0]]))
