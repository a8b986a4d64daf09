"""The configurable faults of a scenario and their ranges (sampled per seed by the simulator)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class BaseLocalisationFault:
    """Odometry reports the true base pose plus a fixed offset drawn once per seed.

    Attributes:
        enabled: Whether the fault is applied.
        radius_m: Position offset drawn uniformly in a disc of this radius, in metres.
        yaw_deg: Heading offset drawn uniformly in [-yaw_deg, yaw_deg], in degrees.
    """

    enabled: bool = False
    radius_m: float = 0.0
    yaw_deg: float = 0.0


@dataclass(frozen=True)
class ToolOffsetFault:
    """The tool sits in the hand at nominal ⊕ offset (the drill placed by a person).

    Attributes:
        enabled: Whether the fault is applied.
        translation_m: Translation drawn uniformly in a ball of this radius, in metres.
        rotation_deg: Rotation about a uniformly drawn axis by an angle uniform in
            [0, rotation_deg], in degrees.
    """

    enabled: bool = False
    translation_m: float = 0.0
    rotation_deg: float = 0.0


@dataclass(frozen=True)
class EncoderOffsetFault:
    """Each joint encoder reads position + a fixed offset drawn once per seed.

    Attributes:
        enabled: Whether the fault is applied.
        max_deg: Offsets uniform in [-max_deg, max_deg] (revolute joints), in degrees;
            prismatic joints get the same number in millimetres.
    """

    enabled: bool = False
    max_deg: float = 0.0


@dataclass(frozen=True)
class CameraIntrinsicsFault:
    """The reported intrinsics differ from the true ones (the image is rendered with the truth).

    Attributes:
        enabled: Whether the fault is applied.
        focal_rel: fx and fy scaled by (1 + u), u uniform in [-focal_rel, focal_rel]
            (one u for both).
        principal_px: cx and cy each shifted by a value uniform in ±principal_px, in pixels.
    """

    enabled: bool = False
    focal_rel: float = 0.0
    principal_px: float = 0.0


@dataclass(frozen=True)
class ImageNoiseFault:
    """Additive Gaussian noise on every pixel channel, rounded and clipped to [0, 255].

    Attributes:
        enabled: Whether the fault is applied.
        sigma: Standard deviation, in 8-bit grey levels.
    """

    enabled: bool = False
    sigma: float = 0.0


@dataclass(frozen=True)
class TagOcclusion:
    """Something hides part of the image during a time window.

    Exactly one of `region_px` (a fixed image rectangle) and `tag_id` (the projected
    footprint of that tag, with its white margin) says what is hidden.

    Attributes:
        region_px: (u_min, v_min, u_max, v_max) in pixels, or None.
        tag_id: The hidden tag, or None.
        t_start_s: Start of the window, in seconds of simulation time.
        t_end_s: End of the window, in seconds (inf: until the end).
    """

    region_px: tuple[float, float, float, float] | None
    tag_id: int | None
    t_start_s: float
    t_end_s: float


@dataclass(frozen=True)
class DroppedFramesFault:
    """Camera frames are lost (no image published) with a fixed probability each.

    Attributes:
        enabled: Whether the fault is applied.
        probability: Chance that a frame is dropped, in [0, 1].
    """

    enabled: bool = False
    probability: float = 0.0


@dataclass(frozen=True)
class ObjectSlipFault:
    """A grasped object sits in the gripper off its handle (box flip), and slowly slides.

    Attributes:
        enabled: Whether the fault is applied.
        translation_m: Offset at grasp time, drawn uniformly in a ball of this radius, metres.
        rotation_deg: Rotation at grasp time about a uniform axis, uniform in
            [-rotation_deg, rotation_deg], in degrees.
        drift_m_s: Speed of the slow slide while held, along a direction drawn once, m/s.
        drift_max_m: Length of the slide after which the grip holds (a box sliding on for
            the whole carry would leave the hand), metres.
    """

    enabled: bool = False
    translation_m: float = 0.0
    rotation_deg: float = 0.0
    drift_m_s: float = 0.0
    drift_max_m: float = 0.0


@dataclass(frozen=True)
class SurfacePoseFault:
    """The surface (table) stands off its nominal pose by a fixed offset drawn once per seed.

    Attributes:
        enabled: Whether the fault is applied.
        translation_m: Horizontal offset drawn uniformly in a disc of this radius, in metres.
        yaw_deg: Rotation about the vertical, uniform in [-yaw_deg, yaw_deg], in degrees.
    """

    enabled: bool = False
    translation_m: float = 0.0
    yaw_deg: float = 0.0


@dataclass(frozen=True)
class Faults:
    """Every fault of the scenario (all disabled by default)."""

    base_localisation: BaseLocalisationFault = BaseLocalisationFault()
    tool_offset: ToolOffsetFault = ToolOffsetFault()
    encoder_offsets: EncoderOffsetFault = EncoderOffsetFault()
    camera_intrinsics: CameraIntrinsicsFault = CameraIntrinsicsFault()
    image_noise: ImageNoiseFault = ImageNoiseFault()
    tag_occlusions: tuple[TagOcclusion, ...] = ()
    dropped_frames: DroppedFramesFault = DroppedFramesFault()
    object_slip: ObjectSlipFault = ObjectSlipFault()
    surface_pose: SurfacePoseFault = SurfacePoseFault()

    def without(self) -> Faults:
        """All faults disabled (the nominal world)."""
        return Faults()
