"""Talos in SAPIEN: a free-floating humanoid standing on the floor under gravity, stiff drives.

Unlike Tiago (`sim/robot.py`: kinematic root, gravity off), the humanoid is fully dynamic: its
root is free, gravity acts on every link and it stands only because its soles rest on the floor
and its joints hold the posture. With SAPIEN 3.0.3 it stands at a 1 ms step with position
drives of stiffness 1e5 and damping 1e3 and friction 1.0 (5 s still: 0.7 mm, 0.05°). With
self-collision between its links the first `scene.step()` segfaults, so the links do not touch
each other (`groups.HUMANOID_GROUPS`; the planner checks self-collision with coal). The sleep
threshold is 0 so PhysX never puts it to sleep (issue 10 saw it fall asleep). The right arm's
collision meshes, the left's with a negative scale in the URDF, are loaded as mirrored copies
(`sim/mirrored_meshes.py`): reflected, they segfaulted the step once the forearm touched the
table. Drive force limits are not the URDF's effort limits: the drives are ideal, like Tiago's.

Joints follow velocity commands exactly like Tiago's (`sim/drive_targets.py`).
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final

import numpy as np
import numpy.typing as npt
import pinocchio as pin
import sapien

from components.robot_model import (
    RobotModel,
    RobotModelError,
    build_robot_model,
    reference_posture,
    talos_spec,
)
from components.scenario import CameraSettings
from components.scenario.objects import TaggedLink
from sim import groups
from sim.camera import mount_head_camera
from sim.drive_targets import DrivenArticulation, JointDrives
from sim.errors import SimError
from sim.mirrored_meshes import unmirrored_collisions
from sim.poses import from_sapien, to_sapien
from sim.scene import add_link_tags, create_scene

SOLE_FRAMES: Final = ("left_sole_link", "right_sole_link")
STANDING_POSTURE: Final = "half_sitting"


@dataclass(frozen=True)
class HumanoidDrives:
    """Position-drive gains (every actuated joint) and contact friction of the humanoid.

    Attributes:
        stiffness: N m/rad.
        damping: N m s/rad.
        force_limit: N m (ideal drives: far above the motors' effort limits).
        friction: Static and dynamic friction of the robot's and the floor's shapes.
    """

    stiffness: float = 1.0e5
    damping: float = 1.0e3
    force_limit: float = 1.0e6
    friction: float = 1.0


def standing_root_pose(
    robot_model: RobotModel,
    q_joints: npt.ArrayLike,
    x_m: float = 0.0,
    y_m: float = 0.0,
    yaw_rad: float = 0.0,
) -> npt.NDArray[np.float64]:
    """The root pose, level at (x, y, yaw), at the height that puts the lower sole on the floor.

    Args:
        robot_model: A free-flyer robot with sole frames (`SOLE_FRAMES`).
        q_joints: Actuated joint positions, spec order.
        x_m: Root position on the floor, in metres.
        y_m: Root position on the floor, in metres.
        yaw_rad: Heading, in radians.

    Returns:
        The world pose of the root, 4x4.
    """
    model = robot_model.model
    data = model.createData()
    q = robot_model.compose_q([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], q_joints)
    pin.framesForwardKinematics(model, data, q)
    sole_z = min(data.oMf[robot_model.frame_id(f)].translation[2] for f in SOLE_FRAMES)
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    return np.array([[c, -s, 0.0, x_m], [s, c, 0.0, y_m], [0.0, 0.0, 1.0, -sole_z], [0, 0, 0, 1.0]])


def tilt_angle(T_world_frame: npt.ArrayLike) -> float:
    """Angle between a frame's z axis and the world's vertical, in radians."""
    return float(np.arccos(np.clip(np.asarray(T_world_frame)[2, 2], -1.0, 1.0)))


def set_floor_friction(scene: sapien.Scene, friction: float) -> None:
    """Give the scene's static shapes (the floor) a material of the given friction."""
    material = sapien.physx.PhysxMaterial(friction, friction, 0.0)
    for entity in scene.entities:
        for component in entity.components:
            if isinstance(component, sapien.physx.PhysxRigidStaticComponent):
                for shape in component.collision_shapes:
                    shape.set_physical_material(material)


def _load_articulation(
    scene: sapien.Scene, urdf_text: str, friction: float, tags: LinkTags
) -> sapien.physx.PhysxArticulation:
    loader = scene.create_urdf_loader()
    loader.set_material(friction, friction, 0.0)
    # The URDF and the mirrored meshes are only read until the build (the other mesh paths
    # are absolute): no folder to keep.
    with tempfile.TemporaryDirectory(prefix="sim_humanoid_") as folder:
        urdf = Path(folder) / "robot.urdf"
        urdf.write_text(unmirrored_collisions(urdf_text, Path(folder)))
        builder = loader.load_file_as_articulation_builder(str(urdf))
        for lb in builder.link_builders:
            lb.collision_groups = list(groups.HUMANOID_GROUPS)
        if tags.links:
            add_link_tags(builder, tags.links, tags.assets)
        articulation = builder.build(fix_root_link=False)
    articulation.set_sleep_threshold(0.0)
    return articulation


@dataclass(frozen=True)
class LinkTags:
    """AprilTags on links of the robot (visuals only: they weigh nothing, collide with nothing).

    Attributes:
        links: The scenario's tagged links.
        assets: Folder for the tag meshes (kept while the scene lives).
    """

    links: tuple[TaggedLink, ...] = ()
    assets: Path = Path()


class Humanoid(DrivenArticulation):
    """The free-floating humanoid articulation and its drives (state lives in PhysX)."""

    def __init__(
        self,
        scene: sapien.Scene,
        robot_model: RobotModel,
        drives: HumanoidDrives = HumanoidDrives(),
        tags: LinkTags = LinkTags(),
    ) -> None:
        """Load the robot of `robot_model` (a free-flyer spec) into `scene`, gravity on, with
        the `tags` on its links.

        Raises:
            SimError: If the spec is not free-flying or SAPIEN's joints differ from the spec.
        """
        if robot_model.spec.base != "free_flyer":
            raise SimError(f"{robot_model.spec.name} is not a free-floating robot")
        self.robot_model = robot_model
        self.articulation = _load_articulation(scene, robot_model.urdf_text, drives.friction, tags)
        self.drives = JointDrives(self.articulation, robot_model)
        self.joint_names = self.drives.names
        self.velocity_limit = self.drives.velocity_limit
        self.links = {link.name: link for link in self.articulation.links}
        for joint in self.drives.joints:
            joint.set_drive_properties(
                drives.stiffness, drives.damping, drives.force_limit, "force"
            )

    @property
    def mass_kg(self) -> float:
        """Total mass of the links as PhysX has them."""
        return float(sum(link.mass for link in self.articulation.links))

    def reset(self, q_joints: npt.ArrayLike, T_world_root: npt.ArrayLike) -> None:
        """Teleport the robot at rest: joints (spec order) and root pose (4x4); targets there."""
        self.articulation.set_root_pose(to_sapien(T_world_root))
        self.articulation.set_root_linear_velocity([0.0, 0.0, 0.0])
        self.articulation.set_root_angular_velocity([0.0, 0.0, 0.0])
        self.drives.reset(q_joints)

    def set_velocity_command(self, joint_velocities: npt.ArrayLike) -> None:
        """Set the commanded joint velocities (spec order, rad/s; clipped to the limits)."""
        self.drives.command(joint_velocities)

    def root_pose(self) -> npt.NDArray[np.float64]:
        """True world pose of the root link (the free-flyer's frame), 4x4."""
        return from_sapien(self.articulation.get_root_pose())


@dataclass
class StandingScene:
    """A scene with the humanoid standing on the floor; `step` advances drives and physics.

    Attributes:
        scene: The SAPIEN scene.
        robot: The humanoid.
        dt_s: Physics step, in seconds.
        camera: The head camera, if one was mounted.
        steps: Physics steps taken since the build.
    """

    scene: sapien.Scene
    robot: Humanoid
    dt_s: float
    camera: sapien.render.RenderCameraComponent | None = None
    steps: int = field(default=0)

    def step(self, n: int = 1) -> None:
        """Advance `n` physics steps (command integrated before each)."""
        for _ in range(n):
            self.robot.advance(self.dt_s)
            self.scene.step()
            self.steps += 1


def build_standing_scene(
    *,
    dt_s: float = 1e-3,
    robot_model: RobotModel | None = None,
    posture: str = STANDING_POSTURE,
    base: tuple[float, float, float] = (0.0, 0.0, 0.0),
    drives: HumanoidDrives = HumanoidDrives(),
    camera: CameraSettings | None = None,
    tags: LinkTags = LinkTags(),
) -> StandingScene:
    """The floor and the humanoid standing on it at an SRDF posture, at rest.

    Args:
        dt_s: Physics step, in seconds.
        robot_model: A prebuilt free-flyer model (Talos built if None).
        posture: SRDF reference configuration to stand in.
        base: Where it stands: root (x m, y m, yaw rad) on the floor.
        drives: Drive gains and friction.
        camera: Head camera to mount on its frame's link (None: physics only; the caller
            selects the shader with `sim.camera.set_camera_shader` first).
        tags: AprilTags on the robot's links.
    """
    sapien.physx.set_scene_config(enable_enhanced_determinism=True)
    robot_model = robot_model or build_robot_model(talos_spec())
    try:
        q_joints = reference_posture(robot_model.spec, posture)
    except RobotModelError as exc:
        raise SimError(str(exc)) from exc
    scene = create_scene(dt_s)
    set_floor_friction(scene, drives.friction)
    robot = Humanoid(scene, robot_model, drives, tags)
    robot.reset(q_joints, standing_root_pose(robot_model, q_joints, *base))
    head = None
    if camera is not None:
        if camera.frame not in robot.links:
            raise SimError(f"camera frame {camera.frame!r} is not a robot link")
        head = mount_head_camera(robot.links[camera.frame], camera)
    return StandingScene(scene, robot, dt_s, head)
