"""The simulated world of a scenario: physics, drives, base, sensors with faults, ground truth.

`World` is the simulator library's entry point; `sim/component.py` wraps it for the bus.
All randomness comes from the run seed (`sim/faults.py`); the world reads no clock.
"""

from __future__ import annotations

import shutil

import numpy as np
import numpy.typing as npt
import sapien

from components.robot_model import RobotModel, build_robot_model
from components.scenario import Scenario
from sim import faults as fault_lib
from sim.assets import new_asset_folder
from sim.base import DiffDriveLimits, PlanarPose, clip_command, integrate_unicycle, wrap_angle
from sim.camera import mount_head_camera, set_camera_shader
from sim.errors import SimError
from sim.ground_truth import ToolContact, ToolContactReader, strongest_contacts
from sim.head_camera import HeadCameraWorld, Region
from sim.poses import from_sapien, planar_matrix
from sim.robot import SimRobot
from sim.scene import build_obstacles, build_part, create_scene


def _is_prismatic(shortname: str) -> bool:
    return shortname.startswith("JointModelP") and not shortname.startswith("JointModelPlanar")


class World(HeadCameraWorld):
    """One simulated run of a scenario with a seed.

    Time advances only through `step` (one physics step) and `step_tick` (one control tick);
    `time_ns` counts simulation time from 0.
    """

    def __init__(
        self,
        scenario: Scenario,
        seed: int,
        *,
        render: bool = True,
        shader: str = "minimal",
        robot_model: RobotModel | None = None,
        eight_bit: bool = True,
    ) -> None:
        """Build the scene: robot at its start pose and home posture, tool at its true pose.

        Args:
            scenario: The scenario.
            seed: Run seed (all faults are drawn from it).
            render: Whether to mount the head camera (False: physics only).
            shader: Camera shader, ``minimal`` (fast) or ``default``.
            robot_model: A prebuilt model of `scenario.robot_spec()` (built if None).
            eight_bit: 8-bit pictures with the minimal shader (faster; `sim/camera.py`).
        """
        sapien.physx.set_scene_config(enable_enhanced_determinism=True)
        self.scenario, self.seed = scenario, seed
        self.robot_model = robot_model or build_robot_model(scenario.robot_spec())
        self.dt_s = scenario.timing.physics_dt_s
        self.base_limits = DiffDriveLimits()
        model = self.robot_model.model
        prismatic = tuple(
            _is_prismatic(model.joints[model.getJointId(j)].shortname())
            for j in self.robot_model.spec.actuated_joints
        )
        self.faults = fault_lib.sample_faults(scenario, seed, prismatic)
        self.T_holder_tool_true = scenario.tool.pose_in_holder.matrix() @ np.array(
            self.faults.T_tool_offset
        )
        self._assets = new_asset_folder()
        if render:
            set_camera_shader(shader, eight_bit)
        self.scene = create_scene(self.dt_s)
        self.part = build_part(self.scene, scenario.part, self._assets)
        self.obstacles = build_obstacles(self.scene, scenario.obstacles)
        self.robot = SimRobot(
            self.scene,
            self.robot_model,
            scenario.tool,
            self.T_holder_tool_true,
            self._assets,
            tagged_links=scenario.robot.tagged_links,
        )
        self.camera = None
        if render:
            if scenario.camera.frame not in self.robot.links:
                raise SimError(f"camera frame {scenario.camera.frame!r} is not a robot link")
            self.camera = mount_head_camera(
                self.robot.links[scenario.camera.frame], scenario.camera
            )
        self._contacts = ToolContactReader(self.scene, scenario.tool.name, self.dt_s)
        # constants read every tick, computed once
        self._dt_ns = scenario.timing.physics_dt_ns
        self._T_tool_tip = scenario.tool.bit.T_tool_tip()
        self.time_ns = 0
        self._base = PlanarPose(*scenario.robot.base_start.as_tuple())
        self._base_cmd = (0.0, 0.0)
        self.reset_robot(scenario.robot.home, self._base)

    def close(self) -> None:
        """Release the scene and delete the generated assets."""
        self.scene = None  # type: ignore[assignment]
        self._contacts.close()
        shutil.rmtree(self._assets, ignore_errors=True)

    # ---- commands and time ------------------------------------------------------------
    def reset_robot(self, joints: npt.ArrayLike, base: PlanarPose) -> None:
        """Teleport the robot (joints in spec order, base pose) at rest, commands zeroed."""
        self.robot.reset(joints)
        self._base = base
        self._base_cmd = (0.0, 0.0)
        self.robot.set_base_pose(base.x_m, base.y_m, base.yaw_rad)

    def command(self, joint_velocity: npt.ArrayLike, v_m_s: float, w_rad_s: float) -> None:
        """Set the command held until the next call.

        Args:
            joint_velocity: Actuated joint velocities, spec order (rad/s, m/s).
            v_m_s: Base forward speed, in m/s.
            w_rad_s: Base turn rate, in rad/s.
        """
        self.robot.command(joint_velocity)
        if not (np.isfinite(v_m_s) and np.isfinite(w_rad_s)):
            raise SimError("base command must be finite")
        self._base_cmd = clip_command(float(v_m_s), float(w_rad_s), self.base_limits)

    def step(self) -> None:
        """Advance one physics step."""
        self._base = integrate_unicycle(self._base, *self._base_cmd, self.dt_s)
        self.robot.set_base_pose(self._base.x_m, self._base.y_m, self._base.yaw_rad)
        self.robot.advance(self.dt_s)
        self.scene.step()
        self.time_ns += self._dt_ns

    def step_tick(self, collect_contacts: bool = False) -> tuple[ToolContact, ...]:
        """Advance one control tick (`timing.steps_per_tick` physics steps).

        Args:
            collect_contacts: Read the tool's contacts after every physics step.

        Returns:
            With `collect_contacts`, for each body the tool touched during the tick, its
            contact at the step of largest force (so no peak between ticks is missed);
            otherwise ().
        """
        per_step = []
        for _ in range(self.scenario.timing.steps_per_tick):
            self.step()
            if collect_contacts:
                per_step.append(self.tool_contacts())
        return strongest_contacts(per_step)

    # ---- sensors (with faults) --------------------------------------------------------
    def encoder_positions(self) -> npt.NDArray[np.float64]:
        """Joint encoder readings: true positions + offsets (spec order, rad or m)."""
        return self.robot.joint_positions() + np.array(self.faults.encoder_offsets)

    def joint_velocities(self) -> npt.NDArray[np.float64]:
        """Joint velocities (spec order, rad/s or m/s)."""
        return self.robot.joint_velocities()

    def base_velocity(self) -> tuple[float, float]:
        """The base's (v m/s, ω rad/s): the clipped command, which the kinematic base follows."""
        return self._base_cmd

    def odometry(self) -> PlanarPose:
        """The base pose the robot believes: true pose + localisation offset."""
        dx, dy, dyaw = self.faults.base_offset
        b = self._base
        return PlanarPose(b.x_m + dx, b.y_m + dy, wrap_angle(b.yaw_rad + dyaw))

    def occlusion_regions(self) -> tuple[Region, ...]:
        """The regions the tag-occlusion faults cover now, pixels."""
        return tuple(
            self._occlusion_region(o)
            for o in fault_lib.active_occlusions(self.scenario, self.time_ns * 1e-9)
        )

    def _occlusion_region(self, occlusion: fault_lib.TagOcclusion) -> Region:
        if occlusion.region_px is not None:
            return occlusion.region_px
        corners = self.project(self.tag_corners_world(int(occlusion.tag_id)))  # type: ignore[arg-type]
        (u0, v0), (u1, v1) = corners.min(axis=0), corners.max(axis=0)
        return (float(u0), float(v0), float(u1), float(v1))

    # ---- ground truth -----------------------------------------------------------------
    def true_base_pose(self) -> PlanarPose:
        """The true base pose."""
        return self._base

    def T_world_base(self) -> npt.NDArray[np.float64]:
        """True base pose, 4x4."""
        return planar_matrix(self._base.x_m, self._base.y_m, self._base.yaw_rad)

    def T_world_tool(self) -> npt.NDArray[np.float64]:
        """True pose of the tool frame (drill), 4x4."""
        return from_sapien(self.robot.tool_link.entity_pose)

    def T_world_tip(self) -> npt.NDArray[np.float64]:
        """True pose of the bit tip (z along the bit), 4x4."""
        return self.T_world_tool() @ self._T_tool_tip

    def T_world_camera(self) -> npt.NDArray[np.float64]:
        """True pose of the camera's optical frame, 4x4."""
        return self.robot.link_pose(self.scenario.camera.frame)

    def T_world_object(self, name: str) -> npt.NDArray[np.float64]:
        """True pose of an object: the part or the tool, 4x4."""
        if name == self.scenario.tool.name:
            return self.T_world_tool()
        if name == self.scenario.part.name:
            return self.scenario.part.pose.matrix()
        raise SimError(f"unknown object {name!r}")

    def tag_corners_world(self, tag_id: int) -> npt.NDArray[np.float64]:
        """The 4 black-border corners of a tag, world frame, (4, 3): OpenCV/ArUco order
        (top-left, top-right, bottom-right, bottom-left in the tag image)."""
        placement = self.scenario.tag_map()[tag_id]
        h = placement.size_m / 2
        local = np.array([[-h, h, 0, 1], [h, h, 0, 1], [h, -h, 0, 1], [-h, -h, 0, 1]]).T
        T = self.T_world_object(placement.object_name) @ np.array(placement.T_object_tag)
        return (T @ local)[:3].T

    def project(self, points_world: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Project world points with the TRUE intrinsics into the head image, (n, 2) px."""
        T_cam_world = np.linalg.inv(self.T_world_camera())
        p = np.asarray(points_world, dtype=np.float64)
        pc = (T_cam_world[:3, :3] @ p.T).T + T_cam_world[:3, 3]
        fx, fy, cx, cy = self.scenario.camera.intrinsics()
        return np.column_stack([fx * pc[:, 0] / pc[:, 2] + cx, fy * pc[:, 1] / pc[:, 2] + cy])

    def tool_contacts(self) -> tuple[ToolContact, ...]:
        """Contacts of the tool (drill body, handle, bit) with the world in the last step."""
        return self._contacts.read()
