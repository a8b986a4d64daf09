"""Guides of the box-flip motions: where the gripper or the held box is along a path.

Poses are 4x4 world transforms. A held box's guide is a box path (`BoxPath`): the gripper
holding handle h follows ``T_world_box(s) · T_box_handle``. Rotations turn about a fixed
world axis at a constant rate, so a half turn (the flip) has a well-defined direction.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.box_flip_problem import BoxFlipProblem
from components.planner.constraints.balance import fixed_frame_constraint
from components.planner.constraints.constraint_set import Constraint
from components.planner.constraints.look_at import LookAtConstraint

WORLD_FRAME = 0


def translated(T: npt.NDArray[np.float64], offset: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """`T` moved by `offset` (3,) in the world."""
    out = T.copy()
    out[:3, 3] += np.asarray(offset, dtype=np.float64)
    return out


def slid(
    Ta: npt.NDArray[np.float64], Tb: npt.NDArray[np.float64], s: float
) -> npt.NDArray[np.float64]:
    """`Ta`'s rotation at the point a fraction `s` of the way from `Ta`'s origin to `Tb`'s."""
    out = Ta.copy()
    out[:3, 3] = (1.0 - s) * Ta[:3, 3] + s * Tb[:3, 3]
    return out


def along_local_z(T: npt.NDArray[np.float64], distance_m: float) -> npt.NDArray[np.float64]:
    """`T` moved by `distance_m` along its own z axis."""
    return translated(T, distance_m * T[:3, 2])


@dataclass(frozen=True)
class Turn:
    """A rotation about a world axis: ``R(s) = exp(s · angle · axis) · R0``."""

    axis: tuple[float, float, float]
    angle_rad: float

    @classmethod
    def between(
        cls, R0: npt.NDArray[np.float64], R1: npt.NDArray[np.float64], long_way: bool = False
    ) -> Turn:
        """The turn from `R0` to `R1`; `long_way` takes the other direction (2π - angle).

        A half turn has no shortest direction: `long_way` then picks the negative one.
        """
        w = pin.log3(R1 @ R0.T)
        angle = float(np.linalg.norm(w))
        if angle < 1e-12:
            return cls((0.0, 0.0, 1.0), 0.0)
        axis = w / angle
        if long_way:
            angle -= 2.0 * np.pi
        return cls(tuple(float(a) for a in axis), angle)  # type: ignore[arg-type]

    def at(self, R0: npt.NDArray[np.float64], s: float) -> npt.NDArray[np.float64]:
        return pin.exp3(np.array(self.axis) * (s * self.angle_rad)) @ R0


@dataclass(frozen=True)
class BoxPath:
    """A piecewise box path: straight translations with constant-rate turns, per piece.

    Attributes:
        poses: (k + 1) world poses (4x4) the box passes through.
        turns: k turns, one per piece (the rotation from pose i to pose i + 1).
    """

    poses: tuple[npt.NDArray[np.float64], ...]
    turns: tuple[Turn, ...]

    @classmethod
    def through(
        cls, poses: Sequence[npt.NDArray[np.float64]], long_way: Sequence[bool] | None = None
    ) -> BoxPath:
        ways = long_way or [False] * (len(poses) - 1)
        turns = tuple(
            Turn.between(a[:3, :3], b[:3, :3], w)
            for a, b, w in zip(poses[:-1], poses[1:], ways, strict=True)
        )
        return cls(tuple(poses), turns)

    def lengths(self, rad_to_m: float) -> npt.NDArray[np.float64]:
        """(k,) piece lengths, translation plus `rad_to_m` times the turn angle."""
        return np.array([
            np.linalg.norm(b[:3, 3] - a[:3, 3]) + rad_to_m * abs(t.angle_rad)
            for a, b, t in zip(self.poses[:-1], self.poses[1:], self.turns, strict=True)
        ], dtype=np.float64)  # fmt: skip

    def steps(self, step_m: float, step_rad: float) -> int:
        """Samples needed so that no sample moves more than `step_m` or turns `step_rad`."""
        n = 0
        for a, b, t in zip(self.poses[:-1], self.poses[1:], self.turns, strict=True):
            d = float(np.linalg.norm(b[:3, 3] - a[:3, 3]))
            n += max(1, int(np.ceil(max(d / step_m, abs(t.angle_rad) / step_rad))))
        return n

    def at(self, s: float) -> npt.NDArray[np.float64]:
        """Box pose at s ∈ [0, 1], pieces weighted by their step counts (uniform sampling)."""
        k = len(self.turns)
        x = min(max(s, 0.0), 1.0) * k
        i = min(int(x), k - 1)
        u = x - i
        a, b = self.poses[i], self.poses[i + 1]
        T = np.eye(4)
        T[:3, :3] = self.turns[i].at(a[:3, :3], u)
        T[:3, 3] = (1.0 - u) * a[:3, 3] + u * b[:3, 3]
        return T


def hand_at(problem: BoxFlipProblem, gripper: str, T_world_grasp: npt.ArrayLike) -> Constraint:
    """The grasp frame of `gripper` at `T_world_grasp` (6-D)."""
    return fixed_frame_constraint(
        f"{gripper} grasp frame",
        problem.gripper_frames[gripper],
        pin.SE3(np.asarray(T_world_grasp)),
    )


def look_at_point(problem: BoxFlipProblem, p_world: npt.ArrayLike) -> Constraint:
    """The head camera's optical axis through a world point (the box on the table)."""
    p = tuple(float(x) for x in np.asarray(p_world))
    return LookAtConstraint("look at the box", problem.camera_frame_id, WORLD_FRAME, p)  # type: ignore[arg-type]


def approach_look_point(problem: BoxFlipProblem, handle: str) -> npt.NDArray[np.float64]:
    """Where the head looks while a hand comes to `handle`, in the box frame (3,): out of the
    handle along its approach axis, between the box and the hand, so that the camera sees
    the box's tags and the gripper's together (looking at the box centre, the hand is at
    the image's edge or out of it)."""
    out = -problem.config.look_out_of_handle_m
    return (problem.T_box_handle[handle] @ np.array([0.0, 0.0, out, 1.0]))[:3]


def look_at_held(
    problem: BoxFlipProblem,
    gripper: str,
    handle: str,
    p_box: npt.ArrayLike = (0.0, 0.0, 0.0),
) -> Constraint:
    """The optical axis through a point of the box (its centre by default, box frame) held
    by `gripper` at `handle`."""
    p_grasp = problem.T_grasp_box(handle) @ np.array([*np.asarray(p_box, dtype=float), 1.0])
    p = tuple(float(x) for x in p_grasp[:3])
    return LookAtConstraint(
        "look at the held box",
        problem.camera_frame_id,
        problem.gripper_frames[gripper],
        p,  # type: ignore[arg-type]
    )
