"""Checking and clipping the velocity commands the simulator receives (pure, no PhysX).

A command with unknown or missing joint names, a wrong length or non-finite values is
rejected (the robot gets the zero command for that tick and the reason is reported); a valid
command is reordered to the robot's joint order and clipped to the joint and base velocity
limits, and the clipped joints are reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from bus_schemas import JointCommand
from sim.base import DiffDriveLimits


@dataclass(frozen=True)
class CommandCheck:
    """What the robot executes for one tick, and what was wrong with the command.

    Attributes:
        velocities: Joint velocities to apply, robot joint order (rad/s or m/s).
        base_linear_m_s: Base forward speed to apply.
        base_angular_rad_s: Base turn rate to apply.
        rejected: Why the command was rejected ("" when accepted or absent).
        clipped: Requested values beyond their limits: name -> requested value (joints by
            name, the base as ``base_linear`` / ``base_angular``).
    """

    velocities: tuple[float, ...]
    base_linear_m_s: float = 0.0
    base_angular_rad_s: float = 0.0
    rejected: str = ""
    clipped: tuple[tuple[str, float], ...] = ()


def zero_command(n_joints: int, rejected: str = "") -> CommandCheck:
    """The zero command (no command yet, or a rejected one)."""
    return CommandCheck(velocities=(0.0,) * n_joints, rejected=rejected)


def _problem(command: JointCommand, names: tuple[str, ...]) -> str:
    if len(command.names) != len(command.velocities_rad_s):
        return f"{len(command.names)} joint names but {len(command.velocities_rad_s)} velocities"
    if len(set(command.names)) != len(command.names):
        return f"repeated joint names in {list(command.names)}"
    if set(command.names) != set(names):
        unknown = sorted(set(command.names) - set(names))
        missing = sorted(set(names) - set(command.names))
        return f"joint names differ from the robot's: unknown {unknown}, missing {missing}"
    values = [*command.velocities_rad_s, command.base_linear_m_s, command.base_angular_rad_s]
    if not all(math.isfinite(v) for v in values):
        return "non-finite velocity in the command"
    return ""


def _clip(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


def check_command(
    command: JointCommand | None,
    names: tuple[str, ...],
    velocity_limits: tuple[float, ...],
    base_limits: DiffDriveLimits,
) -> CommandCheck:
    """Validate, reorder and clip a command.

    Args:
        command: The command for the tick, or None when none came (zero command).
        names: The robot's actuated joints, in its order.
        velocity_limits: Velocity limit of each joint (same order), > 0.
        base_limits: Limits of the differential-drive base.

    Returns:
        The command to apply; `rejected` says why a bad command became the zero command.
    """
    if command is None:
        return zero_command(len(names))
    problem = _problem(command, names)
    if problem:
        return zero_command(len(names), problem)
    by_name = dict(zip(command.names, command.velocities_rad_s, strict=True))
    requested = [
        *((n, by_name[n], lim) for n, lim in zip(names, velocity_limits, strict=True)),
        ("base_linear", command.base_linear_m_s, base_limits.v_m_s),
        ("base_angular", command.base_angular_rad_s, base_limits.w_rad_s),
    ]
    applied = [_clip(float(v), float(lim)) for _, v, lim in requested]
    clipped = tuple(
        (n, float(v)) for (n, v, _), a in zip(requested, applied, strict=True) if a != v
    )
    return CommandCheck(
        velocities=tuple(applied[: len(names)]),
        base_linear_m_s=applied[-2],
        base_angular_rad_s=applied[-1],
        clipped=clipped,
    )
