"""Conversions between 4x4 transforms, planar poses and `sapien.Pose` (quaternion w, x, y, z)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import sapien


def to_sapien(T: npt.ArrayLike) -> sapien.Pose:
    """A 4x4 homogeneous transform as a `sapien.Pose`."""
    return sapien.Pose(np.asarray(T, dtype=np.float64).astype(np.float32))


def from_sapien(pose: sapien.Pose) -> npt.NDArray[np.float64]:
    """A `sapien.Pose` as a 4x4 homogeneous transform (float64)."""
    return np.asarray(pose.to_transformation_matrix(), dtype=np.float64)


def planar_matrix(x_m: float, y_m: float, yaw_rad: float) -> npt.NDArray[np.float64]:
    """The 4x4 transform of a planar pose (z = 0)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s, 0.0, x_m], [s, c, 0.0, y_m], [0.0, 0.0, 1.0, 0.0], [0, 0, 0, 1.0]])


def planar_sapien(x_m: float, y_m: float, yaw_rad: float) -> sapien.Pose:
    """A planar pose as a `sapien.Pose`."""
    return sapien.Pose([x_m, y_m, 0.0], [math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2)])
