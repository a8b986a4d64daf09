"""Collision checking with coal through pinocchio, with one pair set per motion mode.

Modes (each a set of active pairs with its own security margins):

* ``base``: the arm is folded and only the base moves: robot and tool against the world
  (self-collision is constant along such a motion and checked at its ends),
* ``arm``: self-collision pairs and everything against the world,
* ``approach``: as ``arm`` but the bit may enter the part (bit x part pairs off), and the
  pairs with the part use no margin (the tool is meant to be close to it),
* ``exact``: every pair, no margin (independent re-checks),
* ``exact_insert``: as ``exact`` without the bit x part pairs (re-checks of approaches).

`is_valid` runs through coal's sweep-and-prune broadphase (pinocchio's broadphase manager,
whose bounding boxes are inflated by each pair's security margin), so only the pairs whose
boxes overlap reach the narrow phase: about 5x faster than testing every active pair.
`colliding_pairs` tests every active pair (the independent re-check of tests).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import coal
import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.errors import InvalidPlanningInput
from components.planner.shapes import WORLD, Shape

Mode = Literal["base", "arm", "approach", "exact", "exact_insert"]
MODES: tuple[Mode, ...] = ("base", "arm", "approach", "exact", "exact_insert")


@dataclass(frozen=True)
class CollisionConfig:
    """Security margins, in metres.

    Attributes:
        world_margin_m: Robot/tool against static obstacles and the part.
        self_margin_m: Robot against itself.
        part_group: Group name of the part the bit enters on approach edges.
    """

    world_margin_m: float = 0.02
    self_margin_m: float = 0.005
    part_group: str = "part"


def _coal_shape(shape: Shape) -> coal.CollisionGeometry:
    if shape.kind == "box":
        return coal.Box(*shape.size_m)
    return coal.Cylinder(shape.size_m[0], shape.size_m[1])


def build_geometry(
    model: pin.Model, robot_geom: pin.GeometryModel, shapes: Sequence[Shape]
) -> tuple[pin.GeometryModel, dict[str, str]]:
    """Robot geometry plus `shapes`; returns it and the group of every geometry name."""
    geom = pin.GeometryModel(robot_geom)
    geom.removeAllCollisionPairs()
    groups = {g.name: "robot" for g in geom.geometryObjects}
    for i, shape in enumerate(shapes):
        if shape.parent_frame == WORLD:
            joint, frame, placement = 0, 0, pin.SE3(shape.matrix())
        else:
            if not model.existFrame(shape.parent_frame):
                raise InvalidPlanningInput(
                    f"shapes[{i}].parent_frame", f"no frame {shape.parent_frame!r}"
                )
            frame = model.getFrameId(shape.parent_frame)
            joint = model.frames[frame].parentJoint
            placement = model.frames[frame].placement * pin.SE3(shape.matrix())
        geom.addGeometryObject(
            pin.GeometryObject(shape.name, joint, frame, placement, _coal_shape(shape))
        )
        groups[shape.name] = shape.group
    return geom, groups


class CollisionChecker:
    """Validity of configurations (joint limits aside) against self and world collisions.

    `exact_only` self pairs (e.g. finger links, enclosed by the held tool) are checked only
    in ``exact`` mode: planning modes skip them for speed. Not thread-safe (one kinematic
    data buffer).
    """

    def __init__(
        self,
        model: pin.Model,
        geom: pin.GeometryModel,
        groups: dict[str, str],
        self_pairs: Sequence[tuple[str, str]],
        config: CollisionConfig = CollisionConfig(),
        exact_only: Sequence[tuple[str, str]] = (),
    ) -> None:
        self.model, self.data = model, model.createData()
        self.geom = pin.GeometryModel(geom)
        self.geom.removeAllCollisionPairs()
        self.groups, self.config = groups, config
        self._exact_only = {tuple(sorted(p)) for p in exact_only}
        names = [g.name for g in self.geom.geometryObjects]
        index = {n: i for i, n in enumerate(names)}
        world = [n for n in names if self._is_world(n)]
        movers = [n for n in names if not self._is_world(n)]
        kinds: list[str] = []
        for a, b in self_pairs:
            if a in index and b in index:
                self.geom.addCollisionPair(pin.CollisionPair(index[a], index[b]))
                kinds.append("self")
        for m in movers:
            for w in world:
                self.geom.addCollisionPair(pin.CollisionPair(index[m], index[w]))
                kinds.append("world")
        self._pairs = [(names[cp.first], names[cp.second]) for cp in self.geom.collisionPairs]
        self._kinds = kinds
        self._data = {mode: self._mode_data(mode) for mode in MODES}
        # one broadphase per mode, on its own copy of the mode's pair activations and margins
        self._broadphase = {
            mode: pin.BroadPhaseManager_SSaPCollisionManager(self.model, self.geom, gdata.copy())
            for mode, gdata in self._data.items()
        }
        self.checks = 0

    def _is_world(self, name: str) -> bool:
        return self.groups[name] not in ("robot", "tool", "bit")

    def _mode_data(self, mode: Mode) -> pin.GeometryData:
        gdata = pin.GeometryData(self.geom)
        part = self.config.part_group
        for k, ((a, b), kind) in enumerate(zip(self._pairs, self._kinds, strict=True)):
            ga, gb = self.groups[a], self.groups[b]
            touches_part = part in (ga, gb)
            active = not (mode == "base" and kind == "self")
            if (
                not mode.startswith("exact")
                and kind == "self"
                and tuple(sorted((a, b))) in self._exact_only
            ):
                active = False
            if mode in ("approach", "exact_insert") and touches_part and "bit" in (ga, gb):
                active = False
            margin = self.config.self_margin_m if kind == "self" else self.config.world_margin_m
            if mode.startswith("exact") or (mode == "approach" and touches_part):
                margin = 0.0
            gdata.collisionRequests[k].security_margin = margin
            if not active:
                gdata.deactivateCollisionPair(k)
        return gdata

    def is_valid(self, q: npt.NDArray[np.float64], mode: Mode = "arm") -> bool:
        """True when no active pair of `mode` is in collision (within its margin) at `q`."""
        self.checks += 1
        return not pin.computeCollisions(self.model, self.data, self._broadphase[mode], q, True)

    def colliding_pairs(
        self, q: npt.NDArray[np.float64], mode: Mode = "exact"
    ) -> list[tuple[str, str]]:
        """Every active pair of `mode` in collision at `q` (diagnostics, tests)."""
        gdata = self._data[mode]
        pin.computeCollisions(self.model, self.data, self.geom, gdata, q, False)
        return [
            self._pairs[k]
            for k, r in enumerate(gdata.collisionResults)
            if gdata.activeCollisionPairs[k] and r.isCollision()
        ]
