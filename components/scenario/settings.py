"""Robot, timing and camera settings of a scenario."""

from __future__ import annotations

import math
from dataclasses import dataclass

from components.scenario.objects import TaggedLink


@dataclass(frozen=True)
class BasePose:
    """A planar base pose in the world.

    Attributes:
        x_m: Position along world x, in metres.
        y_m: Position along world y, in metres.
        yaw_deg: Heading about world z, in degrees.
    """

    x_m: float
    y_m: float
    yaw_deg: float

    @property
    def yaw_rad(self) -> float:
        return math.radians(self.yaw_deg)

    def as_tuple(self) -> tuple[float, float, float]:
        """(x_m, y_m, yaw_rad), the root layout of `RobotModel.compose_q`."""
        return (self.x_m, self.y_m, self.yaw_rad)


@dataclass(frozen=True)
class RobotSettings:
    """The robot of the scenario.

    Attributes:
        model: Robot kind (``tiago`` or ``talos``).
        base_start: True start pose of the base.
        postures: Named postures, each a tuple of (joint name, position) over every actuated
            joint in the robot spec's order (rad for revolute, m for prismatic joints).
            ``home`` (the folded arm) is always present.
        tagged_links: Links that carry AprilTags (none by default).
    """

    model: str
    base_start: BasePose
    postures: tuple[tuple[str, tuple[tuple[str, float], ...]], ...]
    tagged_links: tuple[TaggedLink, ...] = ()

    def posture(self, name: str) -> tuple[float, ...]:
        """Joint positions of a named posture, in actuated-joint order (rad or m)."""
        for posture_name, joints in self.postures:
            if posture_name == name:
                return tuple(value for _, value in joints)
        raise KeyError(f"no posture {name!r}; postures: {[n for n, _ in self.postures]}")

    @property
    def home(self) -> tuple[float, ...]:
        """The folded-arm posture."""
        return self.posture("home")


@dataclass(frozen=True)
class Timing:
    """Rates of the simulation loop.

    Attributes:
        physics_dt_s: Physics step, in seconds.
        control_hz: Control (bus tick) rate, in hertz; its period is a whole number of steps.
    """

    physics_dt_s: float
    control_hz: float

    @property
    def control_period_ns(self) -> int:
        return round(1e9 / self.control_hz)

    @property
    def physics_dt_ns(self) -> int:
        return round(self.physics_dt_s * 1e9)

    @property
    def steps_per_tick(self) -> int:
        """Physics steps per control tick."""
        return self.control_period_ns // self.physics_dt_ns


@dataclass(frozen=True)
class CameraSettings:
    """The head RGB camera (true, noise-free intrinsics: square pixels, centred).

    Attributes:
        frame: Robot frame of the optical centre (x right, y down, z forward).
        width_px: Image width, in pixels.
        height_px: Image height, in pixels.
        rate_hz: Frame rate, in hertz (a whole number of control ticks per frame).
        fovy_deg: Vertical field of view, in degrees.
        near_m: Near clipping distance, in metres.
        far_m: Far clipping distance, in metres.
    """

    frame: str
    width_px: int
    height_px: int
    rate_hz: float
    fovy_deg: float
    near_m: float = 0.05
    far_m: float = 20.0

    @property
    def period_ns(self) -> int:
        return round(1e9 / self.rate_hz)

    def intrinsics(self) -> tuple[float, float, float, float]:
        """True pinhole intrinsics (fx, fy, cx, cy) in pixels, OpenCV convention.

        OpenCV puts pixel centres at integer coordinates, so the image centre is at
        ((w - 1) / 2, (h - 1) / 2).
        """
        fy = 0.5 * self.height_px / math.tan(math.radians(self.fovy_deg) / 2.0)
        return (fy, fy, (self.width_px - 1) / 2.0, (self.height_px - 1) / 2.0)

    def camera_matrix(self) -> tuple[tuple[float, ...], ...]:
        """The 3x3 camera matrix K of `intrinsics()`."""
        fx, fy, cx, cy = self.intrinsics()
        return ((fx, 0.0, cx), (0.0, fy, cy), (0.0, 0.0, 1.0))
