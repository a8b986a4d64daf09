"""Values going in and out of the task controller: config, state, measurement, command."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from components.controller.control_space import BaseDrive
from components.controller.delay import StampedConfiguration
from components.controller.errors import InvalidControllerConfig
from components.controller.hqp import HqpConfig
from components.controller.limits import LimitsConfig

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class ControllerConfig:
    """Settings of a task controller.

    Attributes:
        hqp: Hierarchical solver settings.
        limits: Command bounds.
        drive: Planar base drive (``differential``: the command has no lateral velocity).
        history_ns: How long measured configurations are kept for delay compensation; must
            exceed the vision latency.
        max_measurement_age_ns: A measurement older than this (image time to now) is no
            longer used; the measured task then falls back to the model.
    """

    hqp: HqpConfig = field(default_factory=HqpConfig)
    limits: LimitsConfig = field(default_factory=LimitsConfig)
    drive: BaseDrive = "differential"
    history_ns: int = 300_000_000
    max_measurement_age_ns: int = 500_000_000

    def __post_init__(self) -> None:
        if self.history_ns <= 0 or self.max_measurement_age_ns <= 0:
            raise InvalidControllerConfig("history_ns and max_measurement_age_ns must be > 0")


@dataclass(frozen=True)
class HeldMeasurement:
    """The last measurement of a measured task, with the configuration at its image time.

    Attributes:
        task: Name of the measured task.
        stamp_ns: Image time.
        T_target_frame: Measured relative pose, 16 floats, row-major 4x4.
        q_image: Measured configuration at the image time (nq floats).
        correction: T_meas(img) · T_model(q_img)⁻¹, 16 floats row-major: the propagated
            measurement at any later q is correction · T_model(q) (see `delay`).
    """

    task: str
    stamp_ns: int
    T_target_frame: tuple[float, ...]
    q_image: tuple[float, ...]
    correction: tuple[float, ...]


@dataclass(frozen=True)
class ControllerState:
    """Everything that changes future commands (there is no QP warm start: PIQP is an
    interior-point solver and each level is solved from scratch).

    Attributes:
        history: Recent measured configurations, oldest first.
        measurements: Last measurement of each measured task.
    """

    history: tuple[StampedConfiguration, ...] = ()
    measurements: tuple[HeldMeasurement, ...] = ()


class Measurement(NamedTuple):
    """A relative pose measured by vision.

    Attributes:
        task: Name of the measured task it is for (e.g. ``gripper_in_handle``).
        T_target_frame: Pose of the task's frame in its target frame, 4x4 (m).
        stamp_ns: Simulation time of the image it comes from.
    """

    task: str
    T_target_frame: FloatArray
    stamp_ns: int


class TaskError(NamedTuple):
    """One task's error at one tick (for the FSM, logs and the paper's Fig. 7).

    Attributes:
        name: Task name.
        level: Priority level, 0 = highest.
        error: e, in the task's units.
        linear_norm: Norm of the length rows (m).
        angular_norm: Norm of the angle rows (rad).
        source: ``model`` or ``measured`` (where the current value came from).
    """

    name: str
    level: int
    error: tuple[float, ...]
    linear_norm: float
    angular_norm: float
    source: str


class Command(NamedTuple):
    """The controller's output for one tick.

    Attributes:
        joint_velocities: Actuated joints in spec order, rad/s (m/s for prismatic).
        base_twist: Differential drive: (v m/s, ω rad/s); holonomic planar: (vx, vy, ω);
            free flyer: its 6-D body twist; fixed base: empty.
        u: The whole command vector, (nu,).
        v: The model velocity it amounts to, (nv,).
        errors: Every task's error.
        status: ``ok``, ``qp_failed`` (a level kept the higher levels' solution) or
            ``invalid_input`` (non-finite input: zero command).
        qp_solves: Levels that needed PIQP (a bound was active).
    """

    joint_velocities: FloatArray
    base_twist: FloatArray
    u: FloatArray
    v: FloatArray
    errors: tuple[TaskError, ...]
    status: str
    qp_solves: int = 0
