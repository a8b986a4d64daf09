"""Poses as written in scenario files: a translation and roll-pitch-yaw angles in degrees."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

Vec3 = tuple[float, float, float]


def rpy_matrix(rpy_rad: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Rotation of URDF roll-pitch-yaw angles: R = Rz(yaw) Ry(pitch) Rx(roll).

    Args:
        rpy_rad: (roll, pitch, yaw), in radians.

    Returns:
        The 3x3 rotation matrix.
    """
    r, p, y = (float(a) for a in np.asarray(rpy_rad, dtype=np.float64))
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def homogeneous(R: npt.ArrayLike, t: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """4x4 homogeneous transform from a 3x3 rotation and a translation (metres)."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=np.float64)
    T[:3, 3] = np.asarray(t, dtype=np.float64)
    return T


def matrix_tuple(T: npt.ArrayLike) -> tuple[tuple[float, ...], ...]:
    """A 4x4 matrix as nested tuples (hashable, for frozen dataclasses)."""
    return tuple(tuple(float(x) for x in row) for row in np.asarray(T, dtype=np.float64))


@dataclass(frozen=True)
class Pose:
    """A rigid pose in a scenario file: `T_parent_child` written as translation + rpy.

    Attributes:
        xyz_m: Translation of the child frame in the parent frame, in metres.
        rpy_deg: URDF roll, pitch, yaw of the child frame, in degrees
            (R = Rz(yaw) Ry(pitch) Rx(roll)).
    """

    xyz_m: Vec3 = (0.0, 0.0, 0.0)
    rpy_deg: Vec3 = (0.0, 0.0, 0.0)

    def matrix(self) -> npt.NDArray[np.float64]:
        """The 4x4 homogeneous transform `T_parent_child`."""
        return homogeneous(rpy_matrix(np.radians(self.rpy_deg)), self.xyz_m)
