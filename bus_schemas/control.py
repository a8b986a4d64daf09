"""Robot state and commands, and what the controller reports about its tasks."""

from __future__ import annotations

from bus_schemas.geometry import Pose, Pose2D
from bus_schemas.header import Header
from bus_schemas.record import Record


class JointState(Record, frozen=True, tag="control.JointState/1"):
    """Measured joint positions (encoders) and the base odometry, one per control tick.

    Attributes:
        names: Actuated joint names, in the order of the arrays.
        positions_rad: Encoder readings (rad, or m for prismatic joints).
        velocities_rad_s: Joint velocities (rad/s or m/s).
        base_odometry: Where the robot believes its base is (with the localisation error).
        base_linear_m_s: Measured forward velocity of the base.
        base_angular_rad_s: Measured yaw rate of the base.
    """

    header: Header
    names: tuple[str, ...]
    positions_rad: tuple[float, ...]
    velocities_rad_s: tuple[float, ...]
    base_odometry: Pose2D | None = None
    base_linear_m_s: float = 0.0
    base_angular_rad_s: float = 0.0


class RootEstimate(Record, frozen=True, tag="control.RootEstimate/1"):
    """Where a free-floating robot (a humanoid) believes its root is, one per control tick.

    What a real humanoid's state estimator reports (IMU and leg odometry): the full 6-D pose of
    the root frame, with its localisation error. A planar `Pose2D` cannot carry it: the root's
    height, roll and pitch matter to a balance controller. Published next to `JointState`.

    Attributes:
        frame: The root link, e.g. ``base_link``; `pose` is ``T_world_<frame>``.
        pose: The estimated root pose in the world.
        linear_velocity_m_s: Velocity of the root frame's origin, world axes (of the estimate).
        angular_velocity_rad_s: Angular velocity of the root, world axes (of the estimate).
    """

    header: Header
    frame: str
    pose: Pose
    linear_velocity_m_s: tuple[float, float, float]
    angular_velocity_rad_s: tuple[float, float, float]


class JointCommand(Record, frozen=True, tag="control.JointCommand/1"):
    """Velocity command for one control tick: actuated joints and the differential-drive base."""

    header: Header
    names: tuple[str, ...]
    velocities_rad_s: tuple[float, ...]
    base_linear_m_s: float = 0.0
    base_angular_rad_s: float = 0.0


class TaskError(Record, frozen=True):
    """The error of one task of the hierarchy at one tick.

    Attributes:
        name: Task name, e.g. ``tool_wrt_hole``.
        level: Priority level, 0 = highest.
        error: The error vector (SE(3) log: linear then angular; Rⁿ: difference).
        linear_norm: Norm of the linear part (m), or of the whole vector for Rⁿ tasks.
        angular_norm: Norm of the angular part (rad), 0 for Rⁿ tasks.
        measured: True when the task's value came from a measurement (vision).
    """

    name: str
    level: int
    error: tuple[float, ...]
    linear_norm: float
    angular_norm: float = 0.0
    measured: bool = False


class TaskErrors(Record, frozen=True, tag="control.TaskErrors/1"):
    """Every task error of the active controller, published every control tick."""

    header: Header
    part_index: int
    tasks: tuple[TaskError, ...] = ()


class GripperCommand(Record, frozen=True, tag="control.GripperCommand/1"):
    """Close (attach) or open (detach) a gripper on a handle."""

    header: Header
    gripper: str
    close: bool
    handle: str = ""
