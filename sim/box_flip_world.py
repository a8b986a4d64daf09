"""The simulated world of a box-flip scenario: Talos standing at a table, a box lying on it.

The humanoid counterpart of `sim/world.py`: the same seeded faults (`sim/faults.py`), no clock
read. The table is a static box at its nominal pose ⊕ the sampled `surface_pose` fault, and
the box lies on it where the scenario puts it relative to the nominal table (so it moves with
the table: the task's goal is in the table frame). The box is a dynamic rigid body with the
scenario's mass. A grasp is the rigid attachment of `sim/attachment.py`, made only when the
gripper's grasp frame is within the handle's tolerance; the `object_slip` offset is applied by
moving the box in the gripper at that moment, and while it is held the box slides slowly in
the grip (`drift_m_s` along the sampled `drift_direction`, handle frame) every control tick,
until it has slid `drift_max_m`.

The robot's sensors: encoders with their offsets, and a root estimate (what a humanoid's
state estimator reports) = the true root pose seen from a world frame that is off by the
sampled `base_localisation` offset (x, y, yaw about the start position), like Tiago's odometry.
"""

from __future__ import annotations

import dataclasses
import math
import shutil
from pathlib import Path
from typing import Final

import numpy as np
import numpy.typing as npt
import pinocchio as pin
import sapien

from components.robot_model import RobotModel, build_robot_model
from components.scenario import Scenario
from components.scenario.objects import Handle, MovableObject, Surface
from components.scenario.task import BoxFlipTask
from sim import faults as fault_lib
from sim import groups
from sim.assets import new_asset_folder
from sim.attachment import Attachment, attach, detach, grasp_error, within_grasp_tolerance
from sim.base import PlanarPose
from sim.camera import set_camera_shader
from sim.errors import SimError
from sim.ground_truth import ToolContact, strongest_contacts, tool_contacts
from sim.head_camera import HeadCameraWorld
from sim.humanoid import (
    LinkTags,
    StandingScene,
    build_standing_scene,
    standing_root_pose,
    tilt_angle,
)
from sim.poses import from_sapien, planar_matrix, to_sapien
from sim.scene import add_tag_visuals

# A closing gripper centres a slightly turned handle between its fingers up to about this
# angle (the fingers' chamfers); beyond it the grasp is refused like one out of `clearance_m`.
GRASP_ANGLE_TOLERANCE_RAD: Final = math.radians(5.0)
TABLE_CLEARANCE_M: Final = 0.0005  # a slipped box's lowest corner above the table's top


def _material(rgb: tuple[float, float, float]) -> sapien.render.RenderMaterial:
    return sapien.render.RenderMaterial(base_color=[*rgb, 1.0], roughness=0.8)


def surface_pose_with_offset(
    T_nominal: npt.ArrayLike, offset: tuple[float, float, float]
) -> npt.NDArray[np.float64]:
    """Nominal pose moved by (dx m, dy m) and turned by dyaw rad about the vertical through it."""
    dx, dy, dyaw = offset
    c, s = math.cos(dyaw), math.sin(dyaw)
    T = np.array(T_nominal, dtype=np.float64)
    T[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ T[:3, :3]
    T[:3, 3] += (dx, dy, 0.0)
    return T


def raised_above_surface(
    T_world_box: npt.NDArray[np.float64],
    box_size_m: tuple[float, float, float],
    T_world_surface: npt.NDArray[np.float64],
    surface_size_m: tuple[float, float, float],
) -> npt.NDArray[np.float64]:
    """A box pose raised (if needed) so that no corner over the table is below its top.

    The grasp-time slip moves a box that still lies on the table: a slip down or a turn
    would put it into the table, and PhysX would push the welded box (and the robot) out at
    once (measured, seed 4: the robot fell). The table stops the box instead; the offset it
    ends with in the hand is in `sim/humanoid_truth` (`T_gripper_object`). The table's top is
    level (its pose fault is a yaw), so raising is a vertical shift.
    """
    half = np.array(box_size_m) / 2.0
    signs = np.array([(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    corners = (T_world_box[:3, :3] @ (signs * half).T).T + T_world_box[:3, 3]
    T_surface_world = np.linalg.inv(T_world_surface)
    local = (T_surface_world[:3, :3] @ corners.T).T + T_surface_world[:3, 3]
    over = np.all(np.abs(local[:, :2]) <= np.array(surface_size_m[:2]) / 2.0, axis=1)
    if not over.any():
        return T_world_box
    depth = surface_size_m[2] / 2.0 - float(local[over, 2].min())
    if depth <= 0.0:
        return T_world_box
    raised = np.array(T_world_box, dtype=np.float64)
    raised[2, 3] += depth + TABLE_CLEARANCE_M
    return raised


def _build_table(
    scene: sapien.Scene, surface: Surface, T_world: npt.NDArray[np.float64], assets: Path
) -> sapien.Entity:
    builder = scene.create_actor_builder()
    half = tuple(s / 2 for s in surface.size_m)
    builder.add_box_collision(sapien.Pose(), half)
    builder.add_box_visual(sapien.Pose(), half, material=_material(surface.color_rgb))
    add_tag_visuals(builder, surface.tags, assets)
    builder.collision_groups = list(groups.WORLD_GROUPS)
    builder.set_initial_pose(to_sapien(T_world))
    return builder.build_static(name=surface.name)


def _dynamic_body(entity: sapien.Entity) -> sapien.physx.PhysxRigidDynamicComponent:
    body = entity.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
    assert isinstance(body, sapien.physx.PhysxRigidDynamicComponent)
    return body


def _build_box(
    scene: sapien.Scene, box: MovableObject, T_world: npt.NDArray[np.float64], assets: Path
) -> sapien.Entity:
    builder = scene.create_actor_builder()
    half = tuple(s / 2 for s in box.size_m)
    builder.add_box_collision(sapien.Pose(), half, density=box.mass_kg / math.prod(box.size_m))
    builder.add_box_visual(sapien.Pose(), half, material=_material(box.color_rgb))
    add_tag_visuals(builder, box.tags, assets)
    builder.collision_groups = list(groups.FREE_GROUPS)
    builder.set_initial_pose(to_sapien(T_world))
    entity = builder.build(name=box.name)
    body = _dynamic_body(entity)
    body.mass = box.mass_kg
    body.set_sleep_threshold(0.0)  # a sleeping box would not notice the table or a release
    return entity


class BoxFlipWorld(HeadCameraWorld):
    """One simulated run of a box-flip scenario with a seed; time advances only by `step`."""

    def __init__(
        self,
        scenario: Scenario,
        seed: int,
        *,
        render: bool = True,
        shader: str = "minimal",
        robot_model: RobotModel | None = None,
        image_size: tuple[int, int] | None = None,
    ) -> None:
        """Build floor, Talos standing at its start pose in `home`, the table and the box.

        Args:
            scenario: A box-flip scenario.
            seed: Run seed (all faults are drawn from it).
            render: Whether to mount the head camera (False: physics only).
            shader: Camera shader, ``minimal`` (fast) or ``default``.
            robot_model: A prebuilt model of `scenario.robot_spec()` (built if None).
            image_size: (width, height) of the head camera instead of the scenario's (same
                field of view), e.g. smaller for fast tests.
        """
        if not isinstance(scenario.task, BoxFlipTask):
            raise SimError(f"{scenario.name}: task {scenario.task.kind!r} is not a box flip")
        self.scenario, self.seed, self.task = scenario, seed, scenario.task
        self.robot_model = robot_model or build_robot_model(scenario.robot_spec())
        self.dt_s = scenario.timing.physics_dt_s
        n_joints = len(self.robot_model.spec.actuated_joints)
        self.faults = fault_lib.sample_faults(scenario, seed, (False,) * n_joints)
        self.box_faults = fault_lib.sample_box_flip_faults(scenario, seed)
        camera = scenario.camera
        if image_size is not None:
            camera = dataclasses.replace(camera, width_px=image_size[0], height_px=image_size[1])
        self.camera_settings = camera
        if render:
            set_camera_shader(shader)
        self._assets = new_asset_folder()
        self._standing: StandingScene = build_standing_scene(
            dt_s=self.dt_s,
            robot_model=self.robot_model,
            camera=camera if render else None,
            tags=LinkTags(scenario.robot.tagged_links, self._assets),
        )
        self.scene, self.robot, self.camera = (
            self._standing.scene,
            self._standing.robot,
            self._standing.camera,
        )
        surface = self.task.surface
        self.T_world_surface_true = surface_pose_with_offset(
            surface.pose.matrix(), self.box_faults.surface_offset
        )
        self.table = _build_table(self.scene, surface, self.T_world_surface_true, self._assets)
        T_surface_box = np.linalg.inv(surface.pose.matrix()) @ self.task.box.pose.matrix()
        self.box = _build_box(
            self.scene, self.task.box, self.T_world_surface_true @ T_surface_box, self._assets
        )
        self._box_body = _dynamic_body(self.box)
        self._com_data = self.robot_model.model.createData()
        self.held: Attachment | None = None
        self.held_by: str | None = None
        self.held_handle: str | None = None
        self.slid_m = 0.0  # how far the held box has slid in the grip (object_slip drift)
        self.time_ns = 0
        start = PlanarPose(*scenario.robot.base_start.as_tuple())
        T_start = planar_matrix(start.x_m, start.y_m, 0.0)
        # The estimator's world is off by the localisation fault, turned about the start.
        self.T_estimate_world = surface_pose_with_offset(
            T_start, self.faults.base_offset
        ) @ np.linalg.inv(T_start)
        self.reset_robot(scenario.robot.home, start)

    def close(self) -> None:
        """Release the scene and delete the generated assets."""
        self.scene = None  # type: ignore[assignment]
        shutil.rmtree(self._assets, ignore_errors=True)

    # ---- commands and time ------------------------------------------------------------
    def reset_robot(self, joints: npt.ArrayLike, base: PlanarPose) -> None:
        """Teleport the robot standing (soles on the floor) at rest: joints, root on the floor."""
        T_root = standing_root_pose(self.robot_model, joints, base.x_m, base.y_m, base.yaw_rad)
        self.robot.reset(joints, T_root)

    def command(self, joint_velocity: npt.ArrayLike) -> None:
        """Set the joint velocity command (spec order, rad/s) held until the next call."""
        self.robot.set_velocity_command(joint_velocity)

    def step(self, n: int = 1) -> None:
        """Advance `n` physics steps."""
        self._standing.step(n)
        self.time_ns += n * self.scenario.timing.physics_dt_ns

    def step_tick(self, collect_contacts: bool = False) -> tuple[ToolContact, ...]:
        """Advance one control tick (`timing.steps_per_tick` physics steps).

        Args:
            collect_contacts: Read the box's contacts after the tick's last physics step.

        Returns:
            With `collect_contacts`, the box's contact with each body it touches at the end of
            the tick; otherwise (). Unlike the drill's, they are not read at every step: the
            standing robot's sole contacts make PhysX's list long (~0.2 ms per read), and a
            box resting or held has no short impacts to catch.
        """
        self._slip_drift()
        self.step(self.scenario.timing.steps_per_tick)
        if not collect_contacts:
            return ()
        return strongest_contacts([tool_contacts(self.scene, self.task.box.name, self.dt_s)])

    def _slip_drift(self) -> None:
        """One tick of the held box's slow slide in the grip (the `object_slip` drift)."""
        slip = self.scenario.faults.object_slip
        if self.held is None or self.held_handle is None or not slip.enabled:
            return
        step_m = slip.drift_m_s * self.scenario.timing.steps_per_tick * self.dt_s
        step_m = min(step_m, slip.drift_max_m - self.slid_m)
        if step_m <= 0.0:
            return
        T_box_handle = self.task.box.handle(self.held_handle).pose.matrix()
        R_link_handle = (self.held.T_link_object @ T_box_handle)[:3, :3]
        self.held.slide(R_link_handle @ (np.array(self.box_faults.drift_direction) * step_m))
        self.slid_m += step_m

    # ---- the gripper ------------------------------------------------------------------
    def close_gripper(
        self, link: str, handle: str, T_link_grasp: npt.ArrayLike | None = None
    ) -> bool:
        """Close a gripper on a handle of the box: grasp it if the gripper is close enough.

        The grasp holds when the grasp frame is within the handle's `clearance_m` and
        `GRASP_ANGLE_TOLERANCE_RAD` of the handle (`within_grasp_tolerance`). The box is
        then moved in the gripper by the sampled slip (held handle = handle now @ T_slip,
        the residual misalignment kept) and welded to the link there.

        Args:
            link: The gripper's link (e.g. ``gripper_left_base_link``).
            handle: Name of the box's handle.
            T_link_grasp: The grasp frame in the link frame, 4x4 (default: the model's).

        Returns:
            Whether the box is now held by this gripper.

        Raises:
            SimError: If the box is already held.
        """
        if self.held is not None:
            raise SimError(f"the box is already held by {self.held_by}")
        T_world_grasp = self.T_world_grasp(link, T_link_grasp)
        h: Handle = self.task.box.handle(handle)
        T_box_handle = h.pose.matrix()
        T_world_handle = self.T_world_box() @ T_box_handle
        if not within_grasp_tolerance(
            T_world_grasp, T_world_handle, h.clearance_m, GRASP_ANGLE_TOLERANCE_RAD
        ):
            return False
        T_grasp_handle = (
            np.linalg.inv(T_world_grasp) @ T_world_handle @ np.array(self.box_faults.T_slip)
        )
        T_slipped = T_world_grasp @ T_grasp_handle @ np.linalg.inv(T_box_handle)
        self.set_box_pose(
            raised_above_surface(
                T_slipped, self.task.box.size_m, self.T_world_surface_true, self.task.surface.size_m
            )
        )
        self.held, self.held_by = attach(self.box, self.robot.links[link]), link
        self.held_handle, self.slid_m = handle, 0.0
        return True

    def nearest_handle(
        self, link: str, T_link_grasp: npt.ArrayLike | None = None
    ) -> tuple[str, float, float]:
        """The box handle nearest (by position) to a grasp frame: (name, distance m, angle rad)."""
        T_world_grasp = self.T_world_grasp(link, T_link_grasp)
        T_world_box = self.T_world_box()
        errors = [
            (*grasp_error(T_world_grasp, T_world_box @ h.pose.matrix()), h.name)
            for h in self.task.box.handles
        ]
        distance, angle, name = min(errors, key=lambda e: e[0])
        return name, distance, angle

    def open_gripper(self) -> None:
        """Release the box (nothing if it is not held)."""
        if self.held is not None:
            detach(self.held)
            self.held, self.held_by, self.held_handle = None, None, None

    def T_link_grasp(self, link: str) -> npt.NDArray[np.float64] | None:
        """The robot model's grasp frame of a gripper link (``gripper_<side>_grasp`` on
        ``gripper_<side>_base_link``) in the link frame, 4x4; None if the model has none."""
        model = self.robot_model.model
        name = link.replace("_base_link", "_grasp")
        if name == link or not (model.existFrame(name) and model.existFrame(link)):
            return None
        f_link, f_grasp = model.frames[model.getFrameId(link)], model.frames[model.getFrameId(name)]
        if f_link.parentJoint != f_grasp.parentJoint:
            return None
        return np.asarray((f_link.placement.inverse() * f_grasp.placement).homogeneous)

    def T_world_grasp(
        self, link: str, T_link_grasp: npt.ArrayLike | None = None
    ) -> npt.NDArray[np.float64]:
        """True pose of a grasp frame on a robot link, 4x4 (default: the model's grasp frame
        of that link, `T_link_grasp`, or the link frame if it has none)."""
        T = self.robot.link_pose(link)
        if T_link_grasp is None:
            T_link_grasp = self.T_link_grasp(link)
        return T if T_link_grasp is None else T @ np.asarray(T_link_grasp, dtype=np.float64)

    def set_box_pose(self, T_world_box: npt.ArrayLike) -> None:
        """Teleport the box at rest (tests, resets)."""
        self.box.set_pose(to_sapien(T_world_box))
        self._box_body.set_linear_velocity([0.0, 0.0, 0.0])
        self._box_body.set_angular_velocity([0.0, 0.0, 0.0])

    # ---- sensors (with faults) --------------------------------------------------------
    def encoder_positions(self) -> npt.NDArray[np.float64]:
        """Joint encoder readings: true positions + offsets (spec order, rad)."""
        return self.robot.joint_positions() + np.array(self.faults.encoder_offsets)

    def joint_velocities(self) -> npt.NDArray[np.float64]:
        """Joint velocities (spec order, rad/s)."""
        return self.robot.joint_velocities()

    def T_world_root_estimate(self) -> npt.NDArray[np.float64]:
        """The root pose the robot believes: the true one with the localisation fault, 4x4."""
        return self.T_estimate_world @ self.T_world_root()

    def root_velocity_estimate(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(linear m/s of the root frame's origin, angular rad/s), world axes of the estimate."""
        v, w = self.root_velocity()
        R = self.T_estimate_world[:3, :3]
        return R @ v, R @ w

    def odometry(self) -> PlanarPose:
        """The estimated root pose projected on the floor (x, y, heading)."""
        T = self.T_world_root_estimate()
        return PlanarPose(float(T[0, 3]), float(T[1, 3]), math.atan2(T[1, 0], T[0, 0]))

    def base_velocity(self) -> tuple[float, float]:
        """The estimated root's (forward m/s along its heading, yaw rate rad/s)."""
        v, w = self.root_velocity_estimate()
        yaw = self.odometry().yaw_rad
        return float(math.cos(yaw) * v[0] + math.sin(yaw) * v[1]), float(w[2])

    # ---- ground truth -----------------------------------------------------------------
    def T_world_box(self) -> npt.NDArray[np.float64]:
        """True pose of the box, 4x4."""
        return from_sapien(self.box.pose)

    def T_world_surface(self) -> npt.NDArray[np.float64]:
        """True pose of the table (nominal ⊕ fault), 4x4."""
        return from_sapien(self.table.pose)

    def T_world_root(self) -> npt.NDArray[np.float64]:
        """True pose of the robot's root (free-flyer frame), 4x4."""
        return self.robot.root_pose()

    @property
    def root_link(self) -> str:
        """Name of the root link (the free-flyer's frame)."""
        return self.robot.articulation.get_root().name

    def root_velocity(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """True (linear m/s of the root frame's origin, angular rad/s), world axes, (3,) each."""
        root = self.robot.articulation.get_root()
        w = np.asarray(root.angular_velocity, dtype=np.float64)
        v_com = np.asarray(root.linear_velocity, dtype=np.float64)  # PhysX: at the body's COM
        T = self.T_world_root()
        r_com = T[:3, :3] @ from_sapien(root.cmass_local_pose)[:3, 3]  # origin -> COM, world
        return v_com - np.cross(w, r_com), w

    def com_world(self) -> npt.NDArray[np.float64]:
        """True centre of mass of the robot, world frame, (3,).

        The model's (same URDF, same masses as PhysX's links) at the true root pose and joint
        positions, equal to PhysX's within 1e-7 m: ~30 µs where summing the links takes ~1 ms.
        """
        root = self.robot.articulation.get_root_pose()
        w, x, y, z = (float(c) for c in root.q)  # SAPIEN: (w, x, y, z)
        q = self.robot_model.compose_q(
            [*map(float, root.p), x, y, z, w], self.robot.joint_positions()
        )
        return np.array(
            pin.centerOfMass(self.robot_model.model, self._com_data, q), dtype=np.float64
        )

    def root_tilt_rad(self) -> float:
        """Angle between the root's z axis and the vertical, in radians."""
        return tilt_angle(self.T_world_root())

    def T_world_camera(self) -> npt.NDArray[np.float64]:
        """True pose of the camera's optical frame, 4x4."""
        return self.robot.link_pose(self.scenario.camera.frame)
