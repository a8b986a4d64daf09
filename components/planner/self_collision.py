"""Self-collision pairs of a robot without an SRDF, derived like a setup assistant does.

Pairs are disabled when (a) both shapes move with the same joint, (b) their joints are
adjacent in the kinematic tree, (c) they touch (within the margin) at a reference posture
(neutral, folded): such pairs are in contact by construction and can never be separated
in a meaningful way, or (d) they touch in at least `always_ratio` of random samples
(`neighbour_ratio` for shapes two joints apart, like the wrist's).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pinocchio as pin

Pair = tuple[str, str]


def _adjacent(model: pin.Model, a: int, b: int) -> bool:
    return a == b or model.parents[a] == b or model.parents[b] == a


def _colliding(
    model: pin.Model, geom: pin.GeometryModel, q: npt.NDArray[np.float64], margin_m: float
) -> npt.NDArray[np.bool_]:
    data, gdata = model.createData(), pin.GeometryData(geom)
    for request in gdata.collisionRequests:
        request.security_margin = margin_m
    pin.computeCollisions(model, data, geom, gdata, q, False)
    return np.array([r.isCollision() for r in gdata.collisionResults], dtype=bool)


def derive_self_collision_pairs(
    model: pin.Model,
    geom: pin.GeometryModel,
    postures: Sequence[npt.NDArray[np.float64]],
    samples: int = 0,
    seed: int = 0,
    margin_m: float = 0.0,
    always_ratio: float = 0.95,
    neighbour_ratio: float = 0.05,
) -> tuple[Pair, ...]:
    """Pairs of geometry names to check for self-collision.

    Args:
        model: Kinematic model.
        geom: Collision geometry of the robot (and of bodies attached to it).
        postures: (nq,) reference configurations whose contacts are disabled.
        samples: Random configurations for the "always in collision" test (0: skip).
        seed: Seed of those samples.
        margin_m: Security margin of the contact tests, in metres.
        always_ratio: Fraction of samples in collision above which a pair is disabled.
        neighbour_ratio: The same for pairs two joints apart (conservative wrist shapes
            that touch over a large part of the joint range).

    Returns:
        Sorted name pairs (each sorted), deterministic for given inputs.
    """
    candidates = pin.GeometryModel(geom)
    candidates.removeAllCollisionPairs()
    objs = geom.geometryObjects
    for i in range(len(objs)):
        for j in range(i + 1, len(objs)):
            if not _adjacent(model, objs[i].parentJoint, objs[j].parentJoint):
                candidates.addCollisionPair(pin.CollisionPair(i, j))
    keep = np.ones(len(candidates.collisionPairs), dtype=bool)
    for q in postures:
        keep &= ~_colliding(model, candidates, q, margin_m)
    if samples:
        rng = np.random.default_rng(seed)
        lo, hi = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
        counts = np.zeros(len(keep))
        for _ in range(samples):
            q = np.asarray(postures[0], dtype=np.float64).copy()
            bounded = (lo > -1e3) & (hi < 1e3)
            q[bounded] = rng.uniform(lo[bounded], hi[bounded])
            counts += _colliding(model, candidates, q, margin_m)
        keep &= counts < always_ratio * samples
        for k, cp in enumerate(candidates.collisionPairs):
            ja, jb = objs[cp.first].parentJoint, objs[cp.second].parentJoint
            two_apart = (
                model.parents[model.parents[ja]] == jb or model.parents[model.parents[jb]] == ja
            )
            if two_apart and counts[k] >= neighbour_ratio * samples:
                keep[k] = False
    pairs = []
    for k, cp in enumerate(candidates.collisionPairs):
        if keep[k]:
            a, b = objs[cp.first].name, objs[cp.second].name
            pairs.append((min(a, b), max(a, b)))
    return tuple(sorted(pairs))


_CACHE = Path(__file__).with_name("tiago_self_collision.json")
_CACHE_SAMPLES, _CACHE_SEED, _CACHE_MARGIN_M = 2000, 0, 0.005


def tiago_self_collision_pairs() -> tuple[Pair, ...]:
    """Tiago's derived pairs (neutral posture, 2000 samples), from the packaged cache.

    Regenerate with ``python -m components.planner.self_collision`` after a URDF change.
    """
    data = json.loads(_CACHE.read_text())
    return tuple((a, b) for a, b in data["pairs"])


def _write_tiago_cache() -> None:
    from components.robot_model import build_robot_model, tiago_spec

    robot = build_robot_model(tiago_spec())
    pairs = derive_self_collision_pairs(
        robot.model,
        robot.collision_model,
        [robot.neutral()],
        samples=_CACHE_SAMPLES,
        seed=_CACHE_SEED,
        margin_m=_CACHE_MARGIN_M,
    )
    meta = {"samples": _CACHE_SAMPLES, "seed": _CACHE_SEED, "margin_m": _CACHE_MARGIN_M}
    head = json.dumps(meta)[:-1]
    lines = ",\n".join(json.dumps(list(p)) for p in pairs)
    _CACHE.write_text(f'{head}, "pairs": [\n{lines}\n]}}\n')


if __name__ == "__main__":
    _write_tiago_cache()
