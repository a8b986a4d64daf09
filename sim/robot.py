"""Tiago in SAPIEN: the sanitised URDF, the tool as a fixed link on the hand, stiff drives.

Arm, torso and head joints are position-controlled like a real robot: each physics step the
commanded velocity is integrated into the drive target (clipped to the joint limits) and is
also the drive's velocity target, so a constant command is followed without lag. Gravity is
off on the robot's links (ideal gravity compensation). The root is fixed in PhysX and moved
kinematically by `set_base_pose` (see `sim/base.py`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import sapien

from components.robot_model import RobotModel
from components.scenario import Tool
from components.scenario.objects import TaggedLink
from sim import groups
from sim.drive_targets import DrivenArticulation, JointDrives
from sim.errors import SimError
from sim.poses import planar_sapien, to_sapien
from sim.scene import add_link_tags, add_tag_visuals

ARM_DRIVE = (2.0e4, 4.0e2)  # stiffness N m/rad, damping N m s/rad
TORSO_DRIVE = (2.0e5, 1.0e4)  # stiffness N/m, damping N s/m
TOOL_LINK_JOINT = "tool_fixed_joint"


@dataclass(frozen=True)
class DriveGains:
    """Position-drive gains of the robot's joints."""

    revolute: tuple[float, float] = ARM_DRIVE
    prismatic: tuple[float, float] = TORSO_DRIVE


def _add_tool_link(
    builder: sapien.ArticulationBuilder,
    tool: Tool,
    T_holder_tool: npt.NDArray[np.float64],
    assets: Path,
) -> None:
    holders = [lb for lb in builder.link_builders if lb.name == tool.holder_frame]
    if not holders:
        raise SimError(f"tool holder frame {tool.holder_frame!r} is not a link of the robot")
    lb = builder.create_link_builder(holders[0])
    lb.set_name(tool.name)
    lb.set_joint_name(TOOL_LINK_JOINT)
    lb.set_joint_properties("fixed", [], to_sapien(T_holder_tool), sapien.Pose())
    lb.collision_groups = list(groups.TOOL_GROUPS)
    volume = sum(float(np.prod(b.size_m)) for b in tool.boxes)
    density = tool.mass_kg / volume
    for box in tool.boxes:
        half = tuple(s / 2 for s in box.size_m)
        pose = to_sapien(box.pose.matrix())
        lb.add_box_collision(pose, half, density=density)
        lb.add_box_visual(pose, half, material=(*box.color_rgb,))
    bit = tool.bit
    # SAPIEN cylinders run along their local x axis; the bit runs along z of its base frame.
    T_bit = bit.pose.matrix() @ _z_to_x(bit.length_m / 2)
    lb.add_cylinder_collision(
        to_sapien(T_bit), bit.diameter_m / 2, bit.length_m / 2, density=density
    )
    lb.add_cylinder_visual(to_sapien(T_bit), bit.diameter_m / 2, bit.length_m / 2, (0.8, 0.8, 0.85))
    add_tag_visuals(lb, tool.tags, assets)


def _z_to_x(offset_z_m: float) -> npt.NDArray[np.float64]:
    T = np.array(
        [[0.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0, 0, 0, 1.0]]
    )
    T[2, 3] = offset_z_m
    return T


class SimRobot(DrivenArticulation):
    """The robot articulation and its drives (mutable simulation state lives in PhysX)."""

    def __init__(
        self,
        scene: sapien.Scene,
        robot_model: RobotModel,
        tool: Tool,
        T_holder_tool: npt.ArrayLike,
        assets: Path,
        gains: DriveGains = DriveGains(),
        tagged_links: tuple[TaggedLink, ...] = (),
    ) -> None:
        """Load the robot into `scene` with the tool at its TRUE pose in the holder frame.

        Args:
            scene: The SAPIEN scene.
            robot_model: The shared robot model (its sanitised URDF is loaded).
            tool: The tool held in the hand.
            T_holder_tool: True pose of the tool in the holder frame (nominal ⊕ fault), 4x4.
            assets: Folder for generated files (URDF copy, tag meshes).
            gains: Drive gains.
            tagged_links: AprilTags on links of the robot.
        """
        urdf = assets / "robot.urdf"
        urdf.write_text(robot_model.urdf_text)
        loader = scene.create_urdf_loader()
        builder = loader.load_file_as_articulation_builder(str(urdf))
        for lb in builder.link_builders:
            lb.collision_groups = list(groups.ROBOT_GROUPS)
        _add_tool_link(builder, tool, np.asarray(T_holder_tool, dtype=np.float64), assets)
        add_link_tags(builder, tagged_links, assets)
        self.articulation = builder.build(fix_root_link=True)
        self.drives = JointDrives(self.articulation, robot_model)
        self.joint_names = self.drives.names
        self.velocity_limit = self.drives.velocity_limit
        self.links = {link.name: link for link in self.articulation.links}
        self.tool_link = self.links[tool.name]
        for link in self.articulation.links:
            link.disable_gravity = True
        for joint in self.drives.joints:
            k, c = gains.prismatic if joint.type == "prismatic" else gains.revolute
            joint.set_drive_properties(k, c, 1e6, "force")

    def reset(self, q: npt.ArrayLike) -> None:
        """Teleport the joints to `q` (spec order) at rest, drive targets there too."""
        self.drives.reset(q)

    def command(self, velocity: npt.ArrayLike) -> None:
        """Set the commanded joint velocities (spec order, rad/s or m/s; clipped to limits)."""
        self.drives.command(velocity)

    def set_base_pose(self, x_m: float, y_m: float, yaw_rad: float) -> None:
        """Place the (kinematic) root at a planar pose."""
        self.articulation.set_root_pose(planar_sapien(x_m, y_m, yaw_rad))
