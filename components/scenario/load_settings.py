"""Parsing of the robot, timing, camera and fault sections of a scenario file."""

from __future__ import annotations

import math

from components.robot_model import ROBOT_SPECS, RobotModelError, link_names, reference_posture
from components.scenario.faults import (
    BaseLocalisationFault,
    CameraIntrinsicsFault,
    DroppedFramesFault,
    EncoderOffsetFault,
    Faults,
    ImageNoiseFault,
    ObjectSlipFault,
    SurfacePoseFault,
    TagOcclusion,
    ToolOffsetFault,
)
from components.scenario.load_objects import read_tags
from components.scenario.objects import TaggedLink
from components.scenario.reader import TableReader
from components.scenario.settings import BasePose, CameraSettings, RobotSettings, Timing

ROBOTS = ROBOT_SPECS


def _read_posture(r: TableReader, model: str) -> tuple[tuple[str, float], ...]:
    """A posture: every actuated joint, or `from_srdf` (a reference posture of the robot's
    SRDF, e.g. Talos' ``half_sitting``) with the joints that differ from it."""
    spec = ROBOTS[model]()
    joints = spec.actuated_joints
    values: dict[str, float] = {}
    if r.has("from_srdf"):
        name = r.string("from_srdf")
        try:
            values = dict(zip(joints, reference_posture(spec, name), strict=True))
        except RobotModelError as exc:
            raise r.error("from_srdf", str(exc)) from None
    for key in r.keys():
        if key == "from_srdf":
            continue
        if key not in joints:
            raise r.error(key, f"unknown joint (actuated joints: {list(joints)})")
        values[key] = r.number(key)
    missing = [j for j in joints if j not in values]
    if missing:
        raise r.error(missing[0], "missing joint: a posture lists every actuated joint")
    return tuple((j, values[j]) for j in joints)


def read_robot(r: TableReader) -> RobotSettings:
    """The `[robot]` table."""
    model = r.string("model")
    if model not in ROBOTS:
        raise r.error("model", f"expected one of {sorted(ROBOTS)}, got {model!r}")
    start = r.table("base_start")
    base = BasePose(start.number("x_m"), start.number("y_m"), start.number("yaw_deg"))
    start.finish()
    postures_r = r.table("postures")
    postures = tuple(
        (name, _read_posture(postures_r.table(name), model)) for name in postures_r.keys()
    )
    if "home" not in dict(postures):
        raise postures_r.error("home", "missing required posture (the folded arm)")
    tagged = _read_tagged_links(r, model)
    r.finish()
    return RobotSettings(model, base, postures, tagged)


def _read_tagged_links(r: TableReader, model: str) -> tuple[TaggedLink, ...]:
    """The `[[robot.tagged_links]]` array: tags on links of the robot, one entry per link."""
    links = link_names(ROBOTS[model]())
    tagged: list[TaggedLink] = []
    for t in r.tables("tagged_links"):
        link = t.string("link")
        if link not in links:
            raise t.error("link", f"{link!r} is not a link of {model}")
        if any(link == other.link for other in tagged):
            raise t.error("link", f"{link!r} is listed twice")
        tags = read_tags(t, "tags")
        if not tags:
            raise t.error("tags", "a tagged link carries at least one tag")
        t.finish()
        tagged.append(TaggedLink(link, tags))
    return tuple(tagged)


def read_timing(r: TableReader) -> Timing:
    """The `[timing]` table; the control period must be a whole number of physics steps."""
    timing = Timing(
        r.number("physics_dt_s", 0.001, positive=True, maximum=0.01),
        r.number("control_hz", 200.0, positive=True),
    )
    if timing.control_period_ns % timing.physics_dt_ns:
        raise r.error("control_hz", "the control period must be a multiple of physics_dt_s")
    r.finish()
    return timing


def read_camera(r: TableReader, timing: Timing) -> CameraSettings:
    """The `[camera]` table; the frame period must be a whole number of control ticks."""
    camera = CameraSettings(
        frame=r.string("frame", "xtion_rgb_optical_frame"),
        width_px=r.integer("width_px", 640, minimum=16),
        height_px=r.integer("height_px", 480, minimum=16),
        rate_hz=r.number("rate_hz", 10.0, positive=True),
        fovy_deg=r.number("fovy_deg", 45.0, minimum=1.0, maximum=170.0),
        near_m=r.number("near_m", 0.05, positive=True),
        far_m=r.number("far_m", 20.0, positive=True),
    )
    if camera.period_ns % timing.control_period_ns:
        raise r.error("rate_hz", "the frame period must be a multiple of the control period")
    if camera.far_m <= camera.near_m:
        raise r.error("far_m", "expected far_m > near_m")
    r.finish()
    return camera


def _enabled_table(parent: TableReader, key: str) -> TableReader | None:
    return parent.table(key) if parent.has(key) else None


def _occlusion(r: TableReader, tag_ids: set[int]) -> TagOcclusion:
    region = r.vector("region_px", 4) if r.has("region_px") else None
    tag_id = r.integer("tag_id") if r.has("tag_id") else None
    if (region is None) == (tag_id is None):
        raise r.error("", "give exactly one of region_px and tag_id")
    if tag_id is not None and tag_id not in tag_ids:
        raise r.error("tag_id", f"expected a tag of the scenario {sorted(tag_ids)}, got {tag_id}")
    t_start = r.number("t_start_s", 0.0, minimum=0.0)
    t_end = r.number("t_end_s", math.inf) if r.has("t_end_s") else math.inf
    if t_end <= t_start:
        raise r.error("t_end_s", "expected t_end_s > t_start_s")
    r.finish()
    return TagOcclusion(region, tag_id, t_start, t_end)  # type: ignore[arg-type]


def read_faults(root: TableReader, tag_ids: set[int]) -> Faults:
    """The `[faults]` table; an absent fault is disabled."""
    if not root.has("faults"):
        return Faults()
    r = root.table("faults")
    faults = Faults(
        base_localisation=_base(_enabled_table(r, "base_localisation")),
        tool_offset=_tool(_enabled_table(r, "tool_offset")),
        encoder_offsets=_encoders(_enabled_table(r, "encoder_offsets")),
        camera_intrinsics=_intrinsics(_enabled_table(r, "camera_intrinsics")),
        image_noise=_noise(_enabled_table(r, "image_noise")),
        tag_occlusions=tuple(_occlusion(o, tag_ids) for o in r.tables("tag_occlusions")),
        dropped_frames=_dropped(_enabled_table(r, "dropped_frames")),
        object_slip=_slip(_enabled_table(r, "object_slip")),
        surface_pose=_surface(_enabled_table(r, "surface_pose")),
    )
    r.finish()
    return faults


def _base(r: TableReader | None) -> BaseLocalisationFault:
    if r is None:
        return BaseLocalisationFault()
    f = BaseLocalisationFault(
        r.boolean("enabled", True),
        r.number("radius_m", minimum=0.0),
        r.number("yaw_deg", minimum=0.0),
    )
    r.finish()
    return f


def _tool(r: TableReader | None) -> ToolOffsetFault:
    if r is None:
        return ToolOffsetFault()
    f = ToolOffsetFault(
        r.boolean("enabled", True),
        r.number("translation_m", minimum=0.0),
        r.number("rotation_deg", minimum=0.0, maximum=180.0),
    )
    r.finish()
    return f


def _encoders(r: TableReader | None) -> EncoderOffsetFault:
    if r is None:
        return EncoderOffsetFault()
    f = EncoderOffsetFault(r.boolean("enabled", True), r.number("max_deg", minimum=0.0))
    r.finish()
    return f


def _intrinsics(r: TableReader | None) -> CameraIntrinsicsFault:
    if r is None:
        return CameraIntrinsicsFault()
    f = CameraIntrinsicsFault(
        r.boolean("enabled", True),
        r.number("focal_rel", minimum=0.0, maximum=0.5),
        r.number("principal_px", minimum=0.0),
    )
    r.finish()
    return f


def _noise(r: TableReader | None) -> ImageNoiseFault:
    if r is None:
        return ImageNoiseFault()
    f = ImageNoiseFault(r.boolean("enabled", True), r.number("sigma", minimum=0.0))
    r.finish()
    return f


def _dropped(r: TableReader | None) -> DroppedFramesFault:
    if r is None:
        return DroppedFramesFault()
    f = DroppedFramesFault(
        r.boolean("enabled", True), r.number("probability", minimum=0.0, maximum=1.0)
    )
    r.finish()
    return f


def _slip(r: TableReader | None) -> ObjectSlipFault:
    if r is None:
        return ObjectSlipFault()
    f = ObjectSlipFault(
        r.boolean("enabled", True),
        r.number("translation_m", minimum=0.0),
        r.number("rotation_deg", minimum=0.0, maximum=180.0),
        r.number("drift_m_s", 0.0, minimum=0.0),
        r.number("drift_max_m", 0.0, minimum=0.0),
    )
    r.finish()
    return f


def _surface(r: TableReader | None) -> SurfacePoseFault:
    if r is None:
        return SurfacePoseFault()
    f = SurfacePoseFault(
        r.boolean("enabled", True),
        r.number("translation_m", minimum=0.0),
        r.number("yaw_deg", minimum=0.0, maximum=180.0),
    )
    r.finish()
    return f
