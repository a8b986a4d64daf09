"""What both worlds (deburring and box flip) do with the head camera: when a frame is due,
the intrinsics it reports, and the fault-free picture."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import sapien

from components.scenario import Scenario
from sim.camera import capture_rgb
from sim.errors import SimError
from sim.faults import FaultSample


class HeadCameraWorld:
    """Mixin of a world with `scene`, `camera` (None without rendering), `scenario`, `faults`
    and the simulation time `time_ns`."""

    scene: sapien.Scene
    camera: sapien.render.RenderCameraComponent | None
    scenario: Scenario
    faults: FaultSample
    time_ns: int

    def reported_intrinsics(self) -> tuple[float, float, float, float]:
        """(fx, fy, cx, cy) the camera reports, OpenCV convention, pixels."""
        return self.faults.reported_intrinsics

    def frame_index(self) -> int:
        """Index of the camera frame at the current time (frames at multiples of the period)."""
        return self.time_ns // self.scenario.camera.period_ns

    def camera_due(self) -> bool:
        """Whether a camera frame is taken at the current time."""
        return self.time_ns % self.scenario.camera.period_ns == 0

    def render_true(self) -> npt.NDArray[np.uint8]:
        """The head camera image without image faults, (h, w, 3) uint8 RGB."""
        if self.camera is None:
            raise SimError("the world was built with render=False")
        return capture_rgb(self.scene, self.camera)
