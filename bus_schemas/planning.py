"""Plan requests and plans: a trajectory cut into parts, each part on one edge of the graph."""

from __future__ import annotations

from bus_schemas.header import Header
from bus_schemas.ndarray import NDArray
from bus_schemas.record import Record


class PlanRequest(Record, frozen=True, tag="planning.PlanRequest/1"):
    """Ask the planner for a plan of the scenario's task.

    Attributes:
        request_id: Echoed in the answer.
        scenario_toml: The scenario file's text (the planner needs no shared filesystem).
        seed: Planner seed.
        goal: Optional task restriction, e.g. hole names to visit (empty: the whole task).
    """

    header: Header
    request_id: int
    scenario_toml: str
    seed: int
    goal: tuple[str, ...] = ()


class Trajectory(Record, frozen=True):
    """A time-parameterised path, evaluated identically everywhere from its knots.

    Between knots the configuration is the cubic Hermite interpolation of (q, v) in the
    velocity space of the model (see `components.trajectory`).

    Attributes:
        times_s: (k,) strictly increasing knot times from 0.
        q: (k, nq) configurations of the robot model (planar root first).
        v: (k, nv) velocities at the knots.
        joint_names: The model's actuated joint names in q's joint order.
    """

    times_s: NDArray
    q: NDArray
    v: NDArray
    joint_names: tuple[str, ...]


class PlanPart(Record, frozen=True):
    """One part of the plan: an interval on one edge of the constraint graph."""

    t_start_s: float
    t_end_s: float
    edge: str
    kind: str
    gripper: str = ""
    handle: str = ""
    object: str = ""
    surface: str = ""


class Plan(Record, frozen=True, tag="planning.Plan/1"):
    """A successful plan."""

    header: Header
    request_id: int
    trajectory: Trajectory
    parts: tuple[PlanPart, ...]
    planning_iterations: int = 0


class PlanFailed(Record, frozen=True, tag="planning.PlanFailed/1"):
    """No plan: `subject` names what could not be reached (a hole), `reason` says why."""

    header: Header
    request_id: int
    reason: str
    subject: str = ""
