"""Ground truth from PhysX: contacts and forces between the held tool and the world."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sapien


@dataclass(frozen=True)
class ToolContact:
    """The contact between the tool and one world body during the last physics step.

    Attributes:
        body: Name of the world body (e.g. ``part``).
        force_n: Magnitude of the total contact force, in newtons.
        force_world_n: Total force on the tool, world frame, (3,), in newtons.
        points_world_m: Contact points, world frame, in metres.
        min_separation_m: Smallest separation (negative: penetration), in metres.
    """

    body: str
    force_n: float
    force_world_n: tuple[float, float, float]
    points_world_m: tuple[tuple[float, float, float], ...]
    min_separation_m: float


def tool_contacts(scene: sapien.Scene, tool_name: str, dt_s: float) -> tuple[ToolContact, ...]:
    """Contacts of the tool with any other body in the last step, sorted by body name.

    Args:
        scene: The scene (after `step`).
        tool_name: The tool's entity (link) name, unique in the scene.
        dt_s: The physics step, in seconds (impulse / dt = force).
    """
    # PhysX lists contacts in an order that differs between processes (pointer order), so
    # forces are summed with math.fsum (exactly rounded, hence order-independent) and points
    # are sorted: the same physics gives the same bytes, which replay relies on.
    impulses: dict[str, list[np.ndarray]] = {}
    sums: dict[str, tuple[np.ndarray, list[tuple[float, float, float]], float]] = {}
    for contact in scene.get_contacts():
        b0, b1 = contact.bodies
        if b0.entity.name == tool_name:
            sign, other = 1.0, b1
        elif b1.entity.name == tool_name:
            sign, other = -1.0, b0
        else:
            continue
        _, points, sep = sums.get(other.entity.name, (np.zeros(3), [], np.inf))
        parts = impulses.setdefault(other.entity.name, [])
        for point in contact.points:
            # SAPIEN reports the impulse applied on body 0 (checked: a bit pushed into a plate).
            parts.append(sign * np.asarray(point.impulse, dtype=np.float64) / dt_s)
            p = point.position
            points.append((float(p[0]), float(p[1]), float(p[2])))
            sep = min(sep, float(point.separation))
        sums[other.entity.name] = (np.zeros(3), points, sep)
    out = []
    for name, (_, points, sep) in sorted(sums.items()):
        f = np.array([math.fsum(v[i] for v in impulses[name]) for i in range(3)])
        force = (float(f[0]), float(f[1]), float(f[2]))
        out.append(ToolContact(name, float(np.linalg.norm(f)), force, tuple(sorted(points)), sep))
    return tuple(out)


def strongest_contacts(
    per_step: list[tuple[ToolContact, ...]],
) -> tuple[ToolContact, ...]:
    """For each body, the contact of the step where its force was largest, sorted by body.

    Args:
        per_step: The tool contacts of each physics step of a tick.
    """
    best: dict[str, ToolContact] = {}
    for contacts in per_step:
        for contact in contacts:
            held = best.get(contact.body)
            if held is None or contact.force_n > held.force_n:
                best[contact.body] = contact
    return tuple(best[name] for name in sorted(best))
