"""What a robot's SRDF gives the planner: self-collision pairs and named reference postures.

Tiago has no SRDF and derives its pairs (`self_collision.py`); Talos ships one whose
``disable_collisions`` entries (adjacent links, pairs in contact by construction, pairs that
can never meet) leave 887 of the 1235 pairs of `talos_reduced`'s 52 collision shapes. The
pairs feed the same `CollisionChecker` as Tiago's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.collision import CollisionChecker, CollisionConfig, Mode
from components.planner.self_collision import Pair
from components.robot_model import RobotModel, srdf_path


def srdf_self_collision_pairs(
    model: pin.Model, geom: pin.GeometryModel, srdf: Path
) -> tuple[Pair, ...]:
    """Every pair of `geom` minus the SRDF's disabled ones, as sorted name pairs (sorted)."""
    candidates = pin.GeometryModel(geom)
    candidates.removeAllCollisionPairs()
    candidates.addAllCollisionPairs()
    pin.removeCollisionPairs(model, candidates, str(srdf))
    objs = candidates.geometryObjects
    pairs: set[Pair] = set()
    for cp in candidates.collisionPairs:
        a, b = objs[cp.first].name, objs[cp.second].name
        pairs.add((min(a, b), max(a, b)))
    return tuple(sorted(pairs))


def build_self_collision_checker(
    robot: RobotModel, config: CollisionConfig | None = None
) -> CollisionChecker:
    """A checker of the robot against itself only, with the SRDF's pairs (default margins)."""
    geom = robot.collision_model
    pairs = srdf_self_collision_pairs(robot.model, geom, srdf_path(robot))
    groups = {g.name: "robot" for g in geom.geometryObjects}
    return CollisionChecker(robot.model, geom, groups, pairs, config or CollisionConfig())


def is_self_colliding(
    checker: CollisionChecker, q: npt.NDArray[np.float64], mode: Mode = "exact"
) -> bool:
    """True when an active self pair touches at `q`.

    ``exact`` (the default) tests contact with no margin; ``arm`` adds the checker's
    self-collision security margin (what planning uses).
    """
    return not checker.is_valid(q, mode)
