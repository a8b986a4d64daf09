"""Planner settings: sampling budgets, resolutions, speeds. Iteration-bounded, never timed."""

from __future__ import annotations

from dataclasses import dataclass, field

from components.planner.collision import CollisionConfig
from components.planner.projector import ProjectorConfig


@dataclass(frozen=True)
class PlannerConfig:
    """Settings of `plan_task`.

    Attributes:
        fixed_base_samples: Pre-grasp samples tried with the base where it is.
        free_base_samples: Pre-grasp samples tried with a new base pose (then a base motion).
        max_motion_checks: Validity checks allowed to one OMPL query (the effort bound).
        max_simplify_checks: Validity checks allowed to the simplification of its path.
        arm_resolution_rad: Joint-space step between validity checks of arm motions.
        base_resolution_m: Step between validity checks of base motions (SE(2) distance).
        turning_radius_m: Reeds–Shepp turning radius of base motions.
        base_distance_m: Range of base-to-handle horizontal distances sampled.
        approach_step_m: Spacing of the projected knots of approach / retreat lines.
        approach_speed_m_s: Tool speed along approach and retreat lines.
        approach_accel_m_s2: Tool acceleration along approach and retreat lines.
        insertion_margin_m: Extra insertion past the hole's required depth.
        pregrasp_distance_m: Pre-grasp distance in front of each hole entry.
        velocity_scale: Fraction of the URDF joint velocity limits used.
        joint_accel_rad_s2: Joint acceleration limit (the URDF has none), rad/s² or m/s².
        base_speed_m_s: Base linear speed limit.
        base_yaw_rate_rad_s: Base angular speed limit.
        base_accel: Base linear (m/s²) and angular (rad/s²) acceleration limit.
        fov_margin: Tag corners must lie inside this fraction of the image half-size.
        max_tag_view_angle_deg: A tool tag seen more obliquely than this does not count.
        servo_margin_rad / servo_margin_m: Pre-grasp and approach configurations keep every
            revolute (prismatic) joint this far from its limits, so that the visual-servoing
            controller has room to correct the base localisation error (centimetres).
        collision: Security margins.
        projector: Newton projector settings.
    """

    fixed_base_samples: int = 40
    free_base_samples: int = 120
    max_motion_checks: int = 30000
    max_simplify_checks: int = 1500
    arm_resolution_rad: float = 0.02
    base_resolution_m: float = 0.02
    turning_radius_m: float = 0.1
    base_distance_m: tuple[float, float] = (0.45, 0.85)
    approach_step_m: float = 0.0025
    approach_speed_m_s: float = 0.03
    approach_accel_m_s2: float = 0.05
    insertion_margin_m: float = 0.005
    pregrasp_distance_m: float = 0.1
    velocity_scale: float = 0.5
    joint_accel_rad_s2: float = 1.0
    base_speed_m_s: float = 0.3
    base_yaw_rate_rad_s: float = 0.6
    base_accel: float = 0.5
    fov_margin: float = 0.9
    max_tag_view_angle_deg: float = 65.0
    servo_margin_rad: float = 0.25
    servo_margin_m: float = 0.04
    collision: CollisionConfig = field(default_factory=CollisionConfig)
    projector: ProjectorConfig = field(default_factory=ProjectorConfig)


DEFAULT_CONFIG = PlannerConfig()
