"""A one-joint world: the joint follows the commanded velocity, like a position-controlled robot."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from bus_schemas import JointCommand, JointState, Message
from components.runtime.contract import ComponentSpec, InputSpec, stamp


@dataclass(frozen=True)
class PointMassConfig:
    """Attributes: period_ns: tick; joints: joint count; noise_rad: encoder noise std."""

    period_ns: int = 5_000_000
    joints: int = 1
    noise_rad: float = 0.0
    initial_rad: float = 0.0


@dataclass(frozen=True)
class PointMassState:
    q: tuple[float, ...]
    velocity: tuple[float, ...]
    rng: np.random.Generator


class PointMassSim:
    """Publishes the joint state of tick k, then integrates command(k) to reach tick k+1."""

    Config = PointMassConfig

    def __init__(self, config: PointMassConfig) -> None:
        self.config = config
        self.names = tuple(f"joint_{i}" for i in range(config.joints))
        self.spec = ComponentSpec(
            name="sim",
            inputs={"controller/command": InputSpec("barrier", config.period_ns, config.period_ns)},
            outputs={"sim/joint_state": (JointState,)},
            period_ns=config.period_ns,
        )

    def initial_state(self, seed: int) -> PointMassState:
        n = self.config.joints
        return PointMassState(
            (self.config.initial_rad,) * n, (0.0,) * n, np.random.default_rng(seed)
        )

    def step(
        self, state: PointMassState, inbox: Sequence[Message], now_ns: int
    ) -> tuple[PointMassState, list[Message]]:
        commands = [m for m in inbox if isinstance(m, JointCommand)]
        if commands:
            dt = self.config.period_ns * 1e-9
            velocity = commands[-1].velocities_rad_s
            q = tuple(qi + vi * dt for qi, vi in zip(state.q, velocity, strict=True))
            state = replace(state, q=q, velocity=velocity)
        noise = state.rng.normal(0.0, self.config.noise_rad, len(state.q))
        measured = tuple(float(qi + ni) for qi, ni in zip(state.q, noise, strict=True))
        return state, [
            JointState(
                header=stamp(now_ns),
                names=self.names,
                positions_rad=measured,
                velocities_rad_s=state.velocity,
            )
        ]
