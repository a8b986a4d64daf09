"""Parsing of the object sections of a scenario file (tags, tool, part, obstacles)."""

from __future__ import annotations

from components.scenario.geometry import Pose
from components.scenario.objects import (
    Bit,
    Box,
    Handle,
    Hole,
    MovableObject,
    Obstacle,
    Part,
    Surface,
    Tag,
    Tool,
)
from components.scenario.reader import TableReader

ROBOT_FRAMES_HINT = "a frame of the robot model, e.g. hand_grasping_frame or arm_tool_link"


def read_pose(parent: TableReader, key: str, *, required: bool = True) -> Pose:
    """A `{xyz_m = [...], rpy_deg = [...]}` table (missing entries default to zero)."""
    if not required and not parent.has(key):
        return Pose()
    r = parent.table(key)
    pose = Pose(r.vector("xyz_m", 3, (0.0, 0.0, 0.0)), r.vector("rpy_deg", 3, (0.0, 0.0, 0.0)))  # type: ignore[arg-type]
    r.finish()
    return pose


def _color(r: TableReader, default: tuple[float, float, float]) -> tuple[float, float, float]:
    color = r.vector("color_rgb", 3, default)
    for i, c in enumerate(color):
        if not 0.0 <= c <= 1.0:
            raise r.error(f"color_rgb[{i}]", f"expected a number in [0, 1], got {c}")
    return color  # type: ignore[return-value]


def read_tags(parent: TableReader, key: str) -> tuple[Tag, ...]:
    """The `[[...tags]]` array of an object."""
    tags = []
    for r in parent.tables(key):
        tag_id = r.integer("id", minimum=0)
        if tag_id >= 587:
            raise r.error("id", f"expected a 36h11 id in [0, 586], got {tag_id}")
        tags.append(Tag(tag_id, r.number("size_m", positive=True), read_pose(r, "pose")))
        r.finish()
    return tuple(tags)


def read_box(r: TableReader, default_color: tuple[float, float, float]) -> Box:
    box = Box(
        r.string("name"),
        r.vector("size_m", 3, positive=True),  # type: ignore[arg-type]
        read_pose(r, "pose", required=False),
        _color(r, default_color),
    )
    r.finish()
    return box


def read_tool(r: TableReader) -> Tool:
    """The `[tool]` table: the drill held in the hand."""
    boxes = tuple(read_box(b, (0.2, 0.3, 0.7)) for b in r.tables("boxes", min_count=1))
    bit_r = r.table("bit")
    bit = Bit(
        bit_r.number("diameter_m", positive=True),
        bit_r.number("length_m", positive=True),
        read_pose(bit_r, "pose"),
    )
    bit_r.finish()
    tool = Tool(
        name=r.string("name"),
        holder_frame=r.string("holder_frame"),
        pose_in_holder=read_pose(r, "pose_in_holder"),
        mass_kg=r.number("mass_kg", positive=True),
        boxes=boxes,
        bit=bit,
        tags=read_tags(r, "tags"),
    )
    r.finish()
    return tool


def _read_hole(r: TableReader, size: tuple[float, float]) -> Hole:
    hole = Hole(
        name=r.string("name"),
        position_m=r.vector("position_m", 2),  # type: ignore[arg-type]
        axis=r.vector("axis", 3, (0.0, 0.0, -1.0)),  # type: ignore[arg-type]
        diameter_m=r.number("diameter_m", positive=True),
        depth_m=r.number("depth_m", positive=True),
    )
    if hole.axis != (0.0, 0.0, -1.0):
        raise r.error("axis", "expected [0, 0, -1]: only holes perpendicular to the plate")
    margin = hole.diameter_m
    for i, (coord, extent) in enumerate(zip(hole.position_m, size, strict=True)):
        if abs(coord) > extent / 2 - margin:
            raise r.error(f"position_m[{i}]", f"hole must lie inside the plate (|{coord}| too big)")
    r.finish()
    return hole


def read_part(r: TableReader) -> Part:
    """The `[part]` table: the plate with its holes and tags."""
    width, height = r.number("width_m", positive=True), r.number("height_m", positive=True)
    holes = tuple(_read_hole(h, (width, height)) for h in r.tables("holes", min_count=1))
    names = [h.name for h in holes]
    if len(set(names)) != len(names):
        raise r.error("holes", f"hole names must be unique, got {names}")
    part = Part(
        name=r.string("name"),
        pose=read_pose(r, "pose"),
        width_m=width,
        height_m=height,
        thickness_m=r.number("thickness_m", positive=True),
        color_rgb=_color(r, (0.75, 0.75, 0.72)),
        holes=holes,
        tags=read_tags(r, "tags"),
    )
    r.finish()
    return part


def read_obstacles(root: TableReader) -> tuple[Obstacle, ...]:
    """The `[[obstacles]]` array: static world boxes."""
    obstacles = []
    for r in root.tables("obstacles"):
        box = read_box(r, (0.45, 0.42, 0.4))
        obstacles.append(Obstacle(box.name, box.size_m, box.pose, box.color_rgb))
    return tuple(obstacles)


def _read_handle(r: TableReader) -> Handle:
    handle = Handle(
        r.string("name"), read_pose(r, "pose"), r.number("clearance_m", 0.01, positive=True)
    )
    r.finish()
    return handle


def read_box_object(r: TableReader) -> MovableObject:
    """The `[box]` table: the movable box of a box flip, with its handles and tags."""
    handles = tuple(_read_handle(h) for h in r.tables("handles", min_count=1))
    names = [h.name for h in handles]
    if len(set(names)) != len(names):
        raise r.error("handles", f"handle names must be unique, got {names}")
    box = MovableObject(
        name=r.string("name"),
        size_m=r.vector("size_m", 3, positive=True),  # type: ignore[arg-type]
        mass_kg=r.number("mass_kg", positive=True),
        pose=read_pose(r, "pose"),
        color_rgb=_color(r, (0.8, 0.55, 0.25)),
        handles=handles,
        tags=read_tags(r, "tags"),
    )
    r.finish()
    return box


def read_surface(r: TableReader) -> Surface:
    """The `[surface]` table: the static box (table) objects lie on, with tags on top."""
    surface = Surface(
        name=r.string("name"),
        size_m=r.vector("size_m", 3, positive=True),  # type: ignore[arg-type]
        pose=read_pose(r, "pose"),
        color_rgb=_color(r, (0.55, 0.4, 0.3)),
        tags=read_tags(r, "tags"),
    )
    r.finish()
    return surface
