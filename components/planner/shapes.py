"""Collision shapes the planner adds to the robot's own: the held tool and static obstacles."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

ShapeKind = Literal["box", "cylinder"]
WORLD = "world"


@dataclass(frozen=True)
class Shape:
    """A box or a cylinder attached to a robot frame or to the world.

    Attributes:
        name: Unique shape name.
        kind: ``box`` (size = full edges x, y, z) or ``cylinder`` (size = radius, length, 0;
            axis along z).
        size_m: See `kind`, in metres.
        parent_frame: Robot frame it moves with, or ``"world"`` for a static shape.
        T_parent_shape: Pose of the shape centre in the parent frame, 4x4.
        group: Collision group: ``tool``, ``bit`` (may enter holes on approach edges), or
            the name of the world object it belongs to (``part``, ``stand``...).
    """

    name: str
    kind: ShapeKind
    size_m: tuple[float, float, float]
    parent_frame: str
    T_parent_shape: tuple[tuple[float, ...], ...]
    group: str

    def matrix(self) -> npt.NDArray[np.float64]:
        return np.array(self.T_parent_shape, dtype=np.float64)  # (4, 4)
