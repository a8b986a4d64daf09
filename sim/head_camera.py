"""What both worlds (deburring and box flip) do with the head camera: when a frame is due,
the intrinsics it reports, and the fault-free picture."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import sapien

from components.scenario import Scenario
from sim import faults as fault_lib
from sim.camera import RenderInFlight, capture_rgb
from sim.errors import SimError
from sim.faults import FaultSample

Region = tuple[float, float, float, float]  # (u0, v0, u1, v1), pixels


@dataclass(frozen=True)
class PendingFrame:
    """A camera frame taken at `stamp_ns` whose picture may still be rendering.

    Attributes:
        stamp_ns: When it was taken (its image's stamp).
        index: Its frame index (the seed of its noise).
        occlusions: The occluded regions at that time.
        render: The picture in flight; None for a dropped frame.
    """

    stamp_ns: int
    index: int
    occlusions: tuple[Region, ...]
    render: RenderInFlight | None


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

    seed: int

    def occlusion_regions(self) -> tuple[Region, ...]:
        """The image regions occluded now (by the tag-occlusion fault); none by default."""
        return ()

    def start_frame(self) -> PendingFrame:
        """Take the camera frame of the current time: the picture starts rendering, and what
        its faults need from this instant is kept (`finish_frame` gives the image)."""
        if self.camera is None:
            raise SimError("the world was built with render=False")
        index = self.frame_index()
        if fault_lib.frame_dropped(self.scenario, self.seed, index):
            return PendingFrame(self.time_ns, index, (), None)
        occlusions = self.occlusion_regions()
        return PendingFrame(
            self.time_ns, index, occlusions, RenderInFlight(self.scene, self.camera)
        )

    def finish_frame(self, frame: PendingFrame) -> npt.NDArray[np.uint8] | None:
        """The image of a started frame with its faults (None when the frame is dropped).
        Call before the next `start_frame` (or any other render)."""
        if frame.render is None:
            return None
        picture = frame.render.finish()
        return fault_lib.apply_image_faults(
            picture, self.scenario, self.seed, frame.index, list(frame.occlusions)
        )

    def capture(self) -> npt.NDArray[np.uint8] | None:
        """The head camera image of now with its faults (None when the frame is dropped)."""
        return self.finish_frame(self.start_frame())

    def render_true(self) -> npt.NDArray[np.uint8]:
        """The head camera image without image faults, (h, w, 3) uint8 RGB."""
        if self.camera is None:
            raise SimError("the world was built with render=False")
        return capture_rgb(self.scene, self.camera)
