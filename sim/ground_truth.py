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


class ToolContactReader:
    """Reads the contacts of one body (the tool) with the world, after each physics step.

    The names of the bodies touched are cached, keyed by the body object SAPIEN returns
    (the same Python object for the same body while it is referenced, here by the cache):
    two attribute lookups per contact cost a tenth of the reading. All values are read as
    Python floats (``tolist`` converts float32 exactly, as ``float()`` does).
    """

    _MAX_NAMES = 1024  # a bound, in case wrappers were not reused

    def __init__(self, scene: sapien.Scene, tool_name: str, dt_s: float) -> None:
        """Args: the scene, the tool's entity (link) name, the physics step in seconds."""
        self.scene: sapien.Scene = scene
        self.tool_name, self.dt_s = tool_name, dt_s
        self._names: dict[object, str] = {}

    def close(self) -> None:
        """Drop the scene and the bodies held by the cache (the world is closed)."""
        self.scene = None  # type: ignore[assignment]
        self._names.clear()

    def _name(self, body: object) -> str:
        name = self._names.get(body)
        if name is None:
            if len(self._names) >= self._MAX_NAMES:
                self._names.clear()
            name = self._names[body] = body.entity.name  # type: ignore[attr-defined]
        return name

    def read(self) -> tuple[ToolContact, ...]:
        """Contacts of the tool with any other body in the last step, sorted by body name."""
        # PhysX lists contacts in an order that differs between processes (pointer order), so
        # forces are summed with math.fsum (exactly rounded, hence order-independent) and
        # points are sorted: the same physics gives the same bytes, which replay relies on.
        touches: dict[str, _Touch] = {}
        tool, name_of = self.tool_name, self._name
        for contact in self.scene.get_contacts():
            b0, b1 = contact.bodies
            if name_of(b0) == tool:
                sign, other = 1.0, name_of(b1)
            elif name_of(b1) == tool:
                sign, other = -1.0, name_of(b0)
            else:
                continue
            touch = touches.get(other)
            if touch is None:
                touch = touches[other] = _Touch()
            touch.add(contact.points, sign, self.dt_s)
        return tuple(touches[name].contact(name) for name in sorted(touches))


class _Touch:
    """The contact points of the tool with one body in one step, accumulated."""

    def __init__(self) -> None:
        self.fx: list[float] = []
        self.fy: list[float] = []
        self.fz: list[float] = []
        self.points: list[tuple[float, float, float]] = []
        self.separation = math.inf

    def add(self, points: list[sapien.physx.PhysxContactPoint], sign: float, dt_s: float) -> None:
        fx, fy, fz, positions = self.fx, self.fy, self.fz, self.points
        sep = self.separation
        for point in points:
            # SAPIEN reports the impulse applied on body 0 (checked: a bit pushed into a plate).
            ix, iy, iz = point.impulse.tolist()
            fx.append(sign * ix / dt_s)
            fy.append(sign * iy / dt_s)
            fz.append(sign * iz / dt_s)
            px, py, pz = point.position.tolist()
            positions.append((px, py, pz))
            sep = min(sep, float(point.separation))
        self.separation = sep

    def contact(self, body: str) -> ToolContact:
        f = np.array([math.fsum(self.fx), math.fsum(self.fy), math.fsum(self.fz)])
        force = (float(f[0]), float(f[1]), float(f[2]))
        points = tuple(sorted(self.points))
        return ToolContact(body, float(np.linalg.norm(f)), force, points, self.separation)


def tool_contacts(scene: sapien.Scene, tool_name: str, dt_s: float) -> tuple[ToolContact, ...]:
    """Contacts of the tool with any other body in the last step, sorted by body name.

    Args:
        scene: The scene (after `step`).
        tool_name: The tool's entity (link) name, unique in the scene.
        dt_s: The physics step, in seconds (impulse / dt = force).
    """
    return ToolContactReader(scene, tool_name, dt_s).read()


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
