"""A proportional controller: drives every joint of the joint state to a target."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from bus_schemas import JointCommand, JointState, Message
from components.runtime.contract import ComponentSpec, InputSpec, stamp


@dataclass(frozen=True)
class PControllerConfig:
    """Attributes: period_ns: tick (the sim's); gain_per_s: P gain; target_rad; max_rad_s."""

    period_ns: int = 5_000_000
    gain_per_s: float = 2.0
    target_rad: float = 1.0
    max_rad_s: float = 1.0


class PController:
    """For tick k: reads joint_state(k) (lag 0), publishes command(k)."""

    Config = PControllerConfig

    def __init__(self, config: PControllerConfig) -> None:
        self.config = config
        self.spec = ComponentSpec(
            name="controller",
            inputs={"sim/joint_state": InputSpec("barrier", config.period_ns, 0)},
            outputs={"controller/command": (JointCommand,)},
            period_ns=config.period_ns,
        )

    def initial_state(self, seed: int) -> None:
        del seed  # no randomness

    def step(
        self, state: None, inbox: Sequence[Message], now_ns: int
    ) -> tuple[None, list[Message]]:
        states = [m for m in inbox if isinstance(m, JointState)]
        if not states:
            return state, []
        c = self.config
        latest = states[-1]
        velocity = tuple(
            float(min(c.max_rad_s, max(-c.max_rad_s, c.gain_per_s * (c.target_rad - q))))
            for q in latest.positions_rad
        )
        return state, [
            JointCommand(header=stamp(now_ns), names=latest.names, velocities_rad_s=velocity)
        ]
