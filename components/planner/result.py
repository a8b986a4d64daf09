"""What the planner returns: a trajectory cut into parts, or a failure naming its subject."""

from __future__ import annotations

from dataclasses import dataclass

from components.trajectory import Trajectory


@dataclass(frozen=True)
class PlanPart:
    """An interval of the trajectory lying on one edge of the constraint graph.

    Attributes:
        t_start_s: Start time, in seconds.
        t_end_s: End time, in seconds.
        edge: Edge name.
        kind: Edge kind (``transit``, ``approach``, ``retreat``, ...).
        gripper: Gripper of the edge's grasp ("" for leaf motions without one).
        handle: Handle of the edge's grasp ("").
        object: Object of the handle ("").
        surface: Contact surface ("").
        motion: What moves: ``base`` (arm folded), ``arm`` (base fixed) or ``line``
            (straight tool motion along a handle axis).
    """

    t_start_s: float
    t_end_s: float
    edge: str
    kind: str
    gripper: str = ""
    handle: str = ""
    object: str = ""
    surface: str = ""
    motion: str = "arm"


@dataclass(frozen=True)
class PlanStats:
    """Effort spent (counts, deterministic)."""

    collision_checks: int
    samples: int


@dataclass(frozen=True, eq=False)
class PlannedPath:
    """A successful plan.

    Attributes:
        trajectory: Knots of q(t), v(t) (see `Trajectory.evaluate`).
        parts: Consecutive parts covering [0, duration].
        joint_names: Actuated joint names in q's joint order.
        stats: Effort.
    """

    trajectory: Trajectory
    parts: tuple[PlanPart, ...]
    joint_names: tuple[str, ...]
    stats: PlanStats

    @property
    def ok(self) -> bool:
        return True


@dataclass(frozen=True)
class PlanFailure:
    """No plan (an expected outcome, not an exception).

    Attributes:
        subject: What could not be reached (a hole name).
        handle: The graph handle.
        reason: ``out_of_reach``, ``not_visible``, ``in_collision``, ``approach_blocked``
            or ``no_path``.
        detail: Human-readable explanation.
        stats: Effort spent before giving up.
    """

    subject: str
    handle: str
    reason: str
    detail: str
    stats: PlanStats

    @property
    def ok(self) -> bool:
        return False


PlanResult = PlannedPath | PlanFailure
