"""The objects of a scenario: tags, boxes, the held tool (drill), the part with holes, obstacles."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from components.scenario.geometry import Pose, Vec3, homogeneous

RGB = tuple[float, float, float]

# Hole frame in the part frame: x along the part's x, y = -y_part, z = -z_part (into the plate).
_R_PART_HOLE = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class Tag:
    """An AprilTag (family 36h11) stuck on an object.

    Attributes:
        id: Tag id in the 36h11 family (unique in the scenario).
        size_m: Edge of the outer black border, in metres (the white margin is extra).
        pose: `T_object_tag`. Tag frame: origin at the tag centre, x right and y up in the
            tag image, z out of the face.
    """

    id: int
    size_m: float
    pose: Pose


@dataclass(frozen=True)
class TaggedLink:
    """AprilTags fixed on a link of the robot (the grippers' tags of the box flip).

    Vision sees the link as an object named after it, so an edge task can measure a robot
    frame through its own tags instead of through the kinematic chain from the camera.

    Attributes:
        link: A link of the robot's URDF (the object frame of its tags).
        tags: The tags, poses in the link frame.
    """

    link: str
    tags: tuple[Tag, ...]


@dataclass(frozen=True)
class Box:
    """A box shape of an object, in the object's frame.

    Attributes:
        name: Shape name (unique within the object).
        size_m: Full edge lengths (x, y, z), in metres.
        pose: `T_object_box` (box centre and axes).
        color_rgb: Render colour, components in [0, 1].
    """

    name: str
    size_m: Vec3
    pose: Pose
    color_rgb: RGB = (0.6, 0.6, 0.6)


@dataclass(frozen=True)
class Bit:
    """The deburring bit: a cylinder along the z axis of its base frame.

    Attributes:
        diameter_m: Bit diameter, in metres.
        length_m: Length out of the chuck, in metres.
        pose: `T_tool_bitbase`: origin where the bit leaves the chuck, z along the bit.
    """

    diameter_m: float
    length_m: float
    pose: Pose

    def T_tool_tip(self) -> npt.NDArray[np.float64]:
        """Tool-tip frame in the tool frame: at the bit's end, z along the bit, outwards."""
        return self.pose.matrix() @ homogeneous(np.eye(3), (0.0, 0.0, self.length_m))


@dataclass(frozen=True)
class Tool:
    """The tool held rigidly in the robot's hand (the drill).

    Attributes:
        name: Object name (also the name of its frame in the robot model).
        holder_frame: Robot frame the tool is held in (e.g. ``hand_grasping_frame``).
        pose_in_holder: Nominal `T_holder_tool` (what planner and controller believe).
        mass_kg: Total mass, in kilograms.
        boxes: Body and handle shapes, in the tool frame.
        bit: The bit.
        tags: Tags on the tool body.
    """

    name: str
    holder_frame: str
    pose_in_holder: Pose
    mass_kg: float
    boxes: tuple[Box, ...]
    bit: Bit
    tags: tuple[Tag, ...]

    @property
    def tip_frame(self) -> str:
        """Name of the tool-tip frame in the robot model."""
        return f"{self.name}_tip"


@dataclass(frozen=True)
class Hole:
    """A through-hole of the part, perpendicular to the plate.

    Attributes:
        name: Hole name (unique in the part).
        position_m: Centre of the hole's entry on the plate's front face, (x, y) in the part
            frame, in metres.
        axis: Hole axis in the part frame (into the plate; only (0, 0, -1) is supported).
        diameter_m: Hole diameter, in metres.
        depth_m: How deep the bit tip must go past the entry, in metres.
    """

    name: str
    position_m: tuple[float, float]
    axis: Vec3
    diameter_m: float
    depth_m: float

    def T_part_hole(self) -> npt.NDArray[np.float64]:
        """Hole frame in the part frame: origin at the entry centre, z along the axis."""
        return homogeneous(_R_PART_HOLE, (*self.position_m, 0.0))


@dataclass(frozen=True)
class Part:
    """The workpiece: a vertical plate with through-holes and tags.

    The part frame has its origin at the centre of the plate's front face (the face the
    robot works on), x to the right and y up as seen from the front, z out of the front face.

    Attributes:
        name: Object name.
        pose: `T_world_part`.
        width_m: Plate extent along x, in metres.
        height_m: Plate extent along y, in metres.
        thickness_m: Plate extent along z (behind the front face), in metres.
        color_rgb: Render colour.
        holes: The holes.
        tags: Tags on the front face.
    """

    name: str
    pose: Pose
    width_m: float
    height_m: float
    thickness_m: float
    color_rgb: RGB
    holes: tuple[Hole, ...]
    tags: tuple[Tag, ...]

    def hole(self, name: str) -> Hole:
        """The hole called `name` (KeyError if absent)."""
        for hole in self.holes:
            if hole.name == name:
                return hole
        raise KeyError(f"no hole {name!r}; holes: {[h.name for h in self.holes]}")

    def T_world_hole(self, name: str) -> npt.NDArray[np.float64]:
        """Hole frame in the world frame."""
        return self.pose.matrix() @ self.hole(name).T_part_hole()


@dataclass(frozen=True)
class Obstacle:
    """A static box in the world (stand, table, wall).

    Attributes:
        name: Obstacle name.
        size_m: Full edge lengths (x, y, z), in metres.
        pose: `T_world_box` (box centre).
        color_rgb: Render colour.
    """

    name: str
    size_m: Vec3
    pose: Pose
    color_rgb: RGB = (0.5, 0.5, 0.5)


@dataclass(frozen=True)
class TagPlacement:
    """Where a tag is: what the vision needs to turn tag poses into object poses.

    Attributes:
        tag_id: 36h11 id.
        object_name: Name of the object carrying the tag.
        size_m: Black-border edge, in metres.
        T_object_tag: Pose of the tag in the object frame, 4x4.
    """

    tag_id: int
    object_name: str
    size_m: float
    T_object_tag: tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class Handle:
    """Where a gripper may hold a movable object.

    Attributes:
        name: Handle name (unique within the object).
        pose: `T_object_handle`: where the gripper's grasp frame is when it holds the handle
            (z is the approach direction, into the object).
        clearance_m: How far (position) the grasp frame may be from the handle when the
            gripper closes for the grasp to hold.
    """

    name: str
    pose: Pose
    clearance_m: float = 0.01


@dataclass(frozen=True)
class MovableObject:
    """A rigid box the robot moves (the box of the box flip), resting on a surface at start.

    Attributes:
        name: Object name (also its frame name for vision and the planner).
        size_m: Full edge lengths (x, y, z), in metres; the object frame is the box centre.
        mass_kg: Mass, in kilograms.
        pose: `T_world_object` at start.
        color_rgb: Render colour.
        handles: Where grippers may hold it.
        tags: Tags on its faces.
    """

    name: str
    size_m: Vec3
    mass_kg: float
    pose: Pose
    color_rgb: RGB
    handles: tuple[Handle, ...]
    tags: tuple[Tag, ...]

    def handle(self, name: str) -> Handle:
        """The handle called `name` (KeyError if absent)."""
        for handle in self.handles:
            if handle.name == name:
                return handle
        raise KeyError(f"no handle {name!r}; handles: {[h.name for h in self.handles]}")


@dataclass(frozen=True)
class Surface:
    """A static box objects are placed on (the table), with tags on it.

    Attributes:
        name: Surface name.
        size_m: Full edge lengths (x, y, z), in metres; the surface frame is the box centre.
        pose: `T_world_surface` (nominal; the simulator may offset it by a fault).
        color_rgb: Render colour.
        tags: Tags on its top face, in the surface frame.
    """

    name: str
    size_m: Vec3
    pose: Pose
    color_rgb: RGB
    tags: tuple[Tag, ...]

    @property
    def top_z_m(self) -> float:
        """Height of the top face in the surface frame."""
        return self.size_m[2] / 2.0
