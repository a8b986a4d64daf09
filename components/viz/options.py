"""What the Rerun sink logs and how much: decimation, images, batching."""

from __future__ import annotations

from dataclasses import dataclass


class VizError(Exception):
    """Root of the visualisation errors: a bad option, an unreadable recording."""


@dataclass(frozen=True)
class SinkOptions:
    """Options of `RerunSink`; the defaults suit a recording of a whole run.

    Attributes:
        images: Log camera pixels (the pinhole and tag corners are logged either way).
        image_every: Log every Nth non-dropped image of each camera (1: all of them).
        jpeg_quality: JPEG-compress images at this quality (1..100), or None for raw pixels.
        robot_hz: Robots, tool tip and FSM part index are logged at most at this rate (sim time).
        path_period_s: The executed tool-tip path (cumulative) is re-logged at this period.
        path_min_step_m: A tool-tip point closer than this to the last kept one is dropped.
        plan_dt_s: Sampling step of the planned tool-tip path along the plan's time.
        batch_rows: Transforms and scalars are buffered per entity and sent in columns of
            this many rows (1: log every sample at once, for a live viewer).
        believed_robot: Also draw the robot where it believes it is (odometry + encoders).
    """

    images: bool = True
    image_every: int = 1
    jpeg_quality: int | None = 75
    robot_hz: float = 20.0
    path_period_s: float = 0.5
    path_min_step_m: float = 0.002
    plan_dt_s: float = 0.02
    batch_rows: int = 512
    believed_robot: bool = True

    def __post_init__(self) -> None:
        if self.image_every < 1:
            raise VizError(f"image_every must be >= 1, got {self.image_every}")
        if self.jpeg_quality is not None and not 1 <= self.jpeg_quality <= 100:
            raise VizError(f"jpeg_quality must be in 1..100 or None, got {self.jpeg_quality}")
        for name in ("robot_hz", "path_period_s", "plan_dt_s"):
            if getattr(self, name) <= 0:
                raise VizError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.batch_rows < 1:
            raise VizError(f"batch_rows must be >= 1, got {self.batch_rows}")

    @property
    def robot_period_ns(self) -> int:
        return round(1e9 / self.robot_hz)

    @property
    def path_period_ns(self) -> int:
        return round(self.path_period_s * 1e9)
