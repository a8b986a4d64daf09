"""Geometric values on the bus.

Convention (once, for the whole project): ``T_a_b`` is the pose of frame b expressed in frame
a, so ``T_world_tag = T_world_cam @ T_cam_tag``. A `Pose` holds a translation in metres and a
unit quaternion in (x, y, z, w) order.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from bus_schemas.record import Record


class Pose(Record, frozen=True):
    """A rigid transform: translation (m) and unit quaternion (x, y, z, w)."""

    position_m: tuple[float, float, float]
    quaternion_xyzw: tuple[float, float, float, float]

    def matrix(self) -> npt.NDArray[np.float64]:
        """The 4x4 homogeneous matrix."""
        x, y, z, w = self.quaternion_xyzw
        T = np.eye(4)
        T[:3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
        T[:3, 3] = self.position_m
        return T

    @staticmethod
    def from_matrix(T: npt.ArrayLike) -> Pose:
        """From a 4x4 homogeneous matrix (the rotation block must be orthonormal)."""
        M = np.asarray(T, dtype=np.float64)
        quat = _quaternion_from_rotation(M[:3, :3])
        return Pose(
            position_m=(float(M[0, 3]), float(M[1, 3]), float(M[2, 3])),
            quaternion_xyzw=(float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3])),
        )


def _quaternion_from_rotation(R: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    trace = R[0, 0] + R[1, 1] + R[2, 2]
    if trace > 0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4]
    else:
        i = int(np.argmax([R[0, 0], R[1, 1], R[2, 2]]))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = [0.0, 0.0, 0.0, (R[k, j] - R[j, k]) / s]
        q[i] = s / 4
        q[j] = (R[j, i] + R[i, j]) / s
        q[k] = (R[k, i] + R[i, k]) / s
    quat = np.asarray(q, dtype=np.float64)
    quat /= np.linalg.norm(quat)
    return quat if quat[3] >= 0 else -quat


class Pose2D(Record, frozen=True):
    """A planar pose of a mobile base in the world: x, y (m) and yaw (rad)."""

    x_m: float
    y_m: float
    yaw_rad: float


class NamedPose(Record, frozen=True):
    """The pose of a named frame or object, ``T_<frame>_<name>`` with `frame` given."""

    name: str
    frame: str
    pose: Pose
