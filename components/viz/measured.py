"""What vision measured (``vision/object_poses``), drawn in the world next to the truth.

Each measured object is ``world/measured/<name>``: its pose is the camera's true pose at the
image's time times the measured T_camera_object, so the gap to the solid true object is the
vision error alone (localisation and encoder errors do not enter). It is drawn as axes and a
wireframe of the object's shapes, and cleared while the object is not seen. The position and
angle errors against the truth are time series ``vision/<name>/{position_m,angle_rad}``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import rerun as rr

from bus_schemas import ObjectPoses
from components.scenario import Scenario, homogeneous
from components.viz.columns import ColumnBuffer, quaternion_xyzw
from components.viz.truth import TruthHistory, camera_object

MEASURED = "world/measured"
VISION = "vision"
MEASURED_COLOR = (0, 200, 255, 255)


_Placed = list[tuple[npt.NDArray[np.float64], tuple[float, float, float]]]


def _boxes(boxes: _Placed) -> rr.Boxes3D:
    return rr.Boxes3D(
        centers=[T[:3, 3] for T, _ in boxes],
        quaternions=[quaternion_xyzw(T[:3, :3]) for T, _ in boxes],
        half_sizes=[np.asarray(size) / 2 for _, size in boxes],
        colors=[MEASURED_COLOR],
        fill_mode="majorwireframe",
    )


def object_shapes(scenario: Scenario | None) -> dict[str, rr.Boxes3D]:
    """Wireframes, in the object frame, of the objects vision measures (tool and part)."""
    if scenario is None:
        return {}
    bit = scenario.tool.bit
    T_bit = bit.pose.matrix() @ homogeneous(np.eye(3), (0.0, 0.0, bit.length_m / 2))
    tool = [(b.pose.matrix(), b.size_m) for b in scenario.tool.boxes]
    tool.append((T_bit, (bit.diameter_m, bit.diameter_m, bit.length_m)))
    part = scenario.part
    plate = np.eye(4)
    plate[2, 3] = -part.thickness_m / 2
    shapes = {part.name: _boxes([(plate, (part.width_m, part.height_m, part.thickness_m))])}
    shapes[scenario.tool.name] = _boxes(tool)
    return shapes


def angle_between(R_a: npt.NDArray[np.float64], R_b: npt.NDArray[np.float64]) -> float:
    """The angle (rad) of the rotation between two rotation matrices."""
    c = (np.trace(R_a.T @ R_b) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


class MeasuredLog:
    """Draws each image's measured object poses; remembers which are on screen."""

    def __init__(
        self, stream: rr.RecordingStream, columns: ColumnBuffer, scenario: Scenario | None
    ) -> None:
        self.stream, self.columns = stream, columns
        self.shapes = object_shapes(scenario)
        self._shown: set[str] = set()

    def object_poses(self, msg: ObjectPoses, truth: TruthHistory) -> None:
        """Log the measured poses of `msg` (through the camera's true pose at its stamp)."""
        stamp = msg.header.stamp_ns
        T_world_camera = truth.pose(camera_object(msg.camera), stamp)
        seen: set[str] = set()
        if T_world_camera is not None:
            for obj in msg.objects:
                T = T_world_camera @ obj.T_camera_object.matrix()
                self._log_object(obj.name, T)
                seen.add(obj.name)
                T_true = truth.pose(obj.name, stamp)
                if T_true is not None:
                    self._log_error(obj.name, stamp, T, T_true)
        for name in sorted(self._shown - seen):  # out of sight: hide it, break its error lines
            self.stream.log(f"{MEASURED}/{name}", rr.Clear(recursive=True))
            for series in ("position_m", "angle_rad"):
                self.columns.scalar(f"{VISION}/{name}/{series}", stamp, float("nan"))
        self._shown = seen

    def _log_object(self, name: str, T: npt.NDArray[np.float64]) -> None:
        entity = f"{MEASURED}/{name}"
        self.stream.log(
            entity,
            rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]),
            rr.TransformAxes3D(axis_length=0.06),
        )
        if name not in self._shown and name in self.shapes:
            self.stream.log(f"{entity}/shape", self.shapes[name])

    def _log_error(
        self,
        name: str,
        stamp_ns: int,
        T_measured: npt.NDArray[np.float64],
        T_true: npt.NDArray[np.float64],
    ) -> None:
        position = float(np.linalg.norm(T_measured[:3, 3] - T_true[:3, 3]))
        self.columns.scalar(f"{VISION}/{name}/position_m", stamp_ns, position)
        angle = angle_between(T_measured[:3, :3], T_true[:3, :3])
        self.columns.scalar(f"{VISION}/{name}/angle_rad", stamp_ns, angle)
