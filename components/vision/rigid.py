"""Small SE(3) helpers on 4 x 4 homogeneous transforms (``T_<to>_<from>`` convention)."""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt

RIGID_TOLERANCE = 1e-6  # max deviation of R^T R from I and of det(R) from 1


def is_rigid(T: npt.NDArray[np.float64], tol: float = RIGID_TOLERANCE) -> bool:
    """Whether ``T`` (4, 4) is a finite proper rigid transform with last row (0, 0, 0, 1)."""
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        return False
    R = T[:3, :3]
    return bool(
        np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=tol, rtol=0.0)
        and np.allclose(R.T @ R, np.eye(3), atol=tol, rtol=0.0)
        and abs(np.linalg.det(R) - 1.0) < tol
    )


def invert(T: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Inverse of a rigid transform (4, 4)."""
    Ti = np.eye(4)
    R = T[:3, :3]
    Ti[:3, :3] = R.T
    Ti[:3, 3] = -R.T @ T[:3, 3]
    return Ti


def from_rvec_tvec(rvec: npt.ArrayLike, tvec: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Transform (4, 4) from an OpenCV rotation vector (3,) [rad] and translation (3,) [m]."""
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(np.asarray(rvec, dtype=np.float64).reshape(3, 1))[0]
    T[:3, 3] = np.asarray(tvec, dtype=np.float64).reshape(3)
    return T


def to_rvec_tvec(
    T: npt.NDArray[np.float64],
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """OpenCV rotation vector (3, 1) [rad] and translation (3, 1) [m] of a transform (4, 4)."""
    rvec = np.asarray(cv2.Rodrigues(np.ascontiguousarray(T[:3, :3]))[0], dtype=np.float64)
    return rvec.reshape(3, 1), T[:3, 3].reshape(3, 1).copy()


def rotation_angle_rad(R: npt.NDArray[np.float64]) -> float:
    """Angle of a rotation matrix (3, 3), in radians in [0, pi]."""
    c = (np.trace(R) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))
