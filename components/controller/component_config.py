"""Configuration and state of the controller component."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from bus_schemas import Plan
from components.controller.command import ControllerState
from components.controller.errors import InvalidControllerConfig
from components.controller.hqp import HqpConfig
from components.controller.limits import LimitsConfig
from components.controller.measurement import SeenObjects
from components.controller.support import Support
from components.controller.synthesis import SynthesisGains
from components.trajectory import Trajectory


class InvalidComponentConfig(InvalidControllerConfig, ValueError):
    """A controller component config field is out of range (fails at launch)."""


@dataclass(frozen=True)
class ControllerComponentConfig:
    """Configuration of the controller component.

    Attributes:
        scenario: Path of the scenario file (robot, edge targets: the tool tip and holes, or
            the box's handles and the table; control and camera rates).
        open_loop: Never use the measured (vision) task: the paper's comparison.
        gains: Task gains λ of the synthesis (1/s).
        limits: Command bounds (velocity limits, position-limit damping).
        hqp: Hierarchical solver settings.
        vision_latency_ns: The barrier lag on `vision/object_poses`: the tick at t consumes
            the vision results of images stamped at or before t - latency.
        max_measurement_age_ns: A measurement (image time to now) older than this is lost:
            the measured task is dropped and `on_measurement_loss` applies.
        on_measurement_loss: ``slow``: follow the plan without the measured task, the whole
            command scaled by `slow_scale`; ``stop``: zero command until a measurement is back.
        slow_scale: Command scale on a lost measurement with ``slow``, in (0, 1].
    """

    scenario: str
    open_loop: bool = False
    gains: SynthesisGains = field(default_factory=SynthesisGains)
    limits: LimitsConfig = field(default_factory=LimitsConfig)
    hqp: HqpConfig = field(default_factory=HqpConfig)
    vision_latency_ns: int = 100_000_000
    max_measurement_age_ns: int = 350_000_000
    on_measurement_loss: Literal["slow", "stop"] = "slow"
    slow_scale: float = 0.25

    def __post_init__(self) -> None:
        if self.vision_latency_ns < 0:
            raise InvalidComponentConfig(
                f"vision_latency_ns must be >= 0: {self.vision_latency_ns}"
            )
        if self.max_measurement_age_ns <= self.vision_latency_ns:
            raise InvalidComponentConfig(
                f"max_measurement_age_ns ({self.max_measurement_age_ns}) must exceed "
                f"vision_latency_ns ({self.vision_latency_ns}): every measurement is that old"
            )
        if not 0.0 < self.slow_scale <= 1.0:
            raise InvalidComponentConfig(f"slow_scale must be in (0, 1]: {self.slow_scale}")
        if self.on_measurement_loss not in ("slow", "stop"):
            raise InvalidComponentConfig(
                f"on_measurement_loss must be 'slow' or 'stop': {self.on_measurement_loss!r}"
            )


@dataclass(frozen=True)
class ControllerComponentState:
    """Everything that changes future outputs.

    Attributes:
        plan: The last accepted plan.
        trajectory: Its trajectory, ready to evaluate.
        plan_generation: Count of accepted plans (a new plan restarts the measurements).
        control: The task controller's state (configuration history, held measurement).
        active: (plan generation, part index) of the last tick that ran a part.
        seen: Per image set of the edge targets (Tiago: tool and part; box flip: the box,
            the box and the table), the newest image where its objects were all seen.
        support: A humanoid's support: the plan's world on its feet, the soles held.
        gripper_part: (plan generation, part index, t_plan_s) of the last tick that ran a
            part, for the gripper commands at a part's end (box flip only).
        measurement_lost: The measured task is currently dropped for a stale measurement.
        problem: The last invalid-input reason reported ("" when none): reported once.
        joint_names: Joint names of the last joint state (the command's order).
    """

    plan: Plan | None = None
    trajectory: Trajectory | None = None
    plan_generation: int = 0
    control: ControllerState = field(default_factory=ControllerState)
    active: tuple[int, int] = (-1, -1)
    seen: tuple[SeenObjects | None, ...] = ()
    support: Support | None = None
    gripper_part: tuple[int, int, float] = (-1, -1, 0.0)
    measurement_lost: bool = False
    problem: str = ""
    joint_names: tuple[str, ...] = ()
