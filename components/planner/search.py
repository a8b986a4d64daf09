"""The manipulation search: a route in the constraint graph per goal, each edge realised.

For each goal state (a grasp of the next handle), the graph gives the route (e.g.
``retreat, transit, transit, approach``). Leaf edges (``transit``) ending at a pre-grasp
way-point are realised by a sampled, projected, collision-free pre-grasp configuration —
tried with the base where it is first, then with a new base pose reached by a base motion
with the arm folded — and an OMPL motion in the leaf. ``approach`` follows the projected
straight line, ``retreat`` the same line backwards. The task ends with the arm folded.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from components.planner.approach import ApproachLine
from components.planner.arm_motion import plan_arm
from components.planner.constraint_graph import Edge, Grasp
from components.planner.errors import PlannerError
from components.planner.ompl_adapter import plan_base
from components.planner.problem import HandleFrame, PlanningProblem
from components.planner.result import PlanFailure, PlannedPath, PlanPart, PlanResult, PlanStats
from components.planner.sampling import sample_pregrasp
from components.planner.time_param import Knots, along_dense_path, rest_to_rest
from components.trajectory import Trajectory


class _Segment(NamedTuple):
    part: PlanPart  # times filled at assembly
    knots: Knots


class _Failed(Exception):
    def __init__(self, handle: HandleFrame, reason: str, detail: str) -> None:
        super().__init__(detail)
        self.handle, self.reason, self.detail = handle, reason, detail


@dataclass
class _Run:
    problem: PlanningProblem
    seed: int
    rng: np.random.Generator
    q: npt.NDArray[np.float64]
    segments: list[_Segment] = field(default_factory=list)
    line: ApproachLine | None = None
    queries: int = 0
    samples: int = 0

    def next_seed(self) -> int:
        self.queries += 1
        return (self.seed * 1_000_003 + self.queries) % (2**31 - 1) + 1


def _part(edge: Edge | None, motion: str, kind: str = "transit", name: str = "") -> PlanPart:
    if edge is None:
        return PlanPart(0.0, 0.0, name, kind, motion=motion)
    grasp = edge.grasp
    return PlanPart(
        0.0,
        0.0,
        edge.name,
        edge.kind,
        grasp.gripper if grasp else "",
        grasp.handle if grasp else "",
        edge.object or "",
        edge.surface or "",
        motion,
    )


def _add_waypoints(run: _Run, path: npt.NDArray[np.float64], part: PlanPart) -> None:
    p = run.problem
    run.segments.append(_Segment(part, rest_to_rest(p.model, path, p.v_max, p.a_max)))
    run.q = path[-1].copy()


def _move_arm(
    run: _Run, q_to: npt.NDArray[np.float64], part: PlanPart, handle: HandleFrame
) -> None:
    if np.array_equal(run.q, q_to):
        return
    path = plan_arm(run.problem, run.q, q_to, run.next_seed())
    if path is None:
        raise _Failed(
            handle, "no_path", f"no arm motion found to {part.edge!r} within the effort bound"
        )
    _add_waypoints(run, path, part)


def _reach_pregrasp(run: _Run, handle: HandleFrame, edge: Edge, loop: Edge | None) -> None:
    p, cfg = run.problem, run.problem.config
    out = sample_pregrasp(p, handle, run.q, run.rng, False, cfg.fixed_base_samples)
    run.samples += cfg.fixed_base_samples
    if out.sample is not None:
        path = plan_arm(p, run.q, out.sample.q, run.next_seed())
        if path is not None:
            _add_waypoints(run, path, _part(edge, "arm"))
            run.line = out.sample.approach
            return
    moved = sample_pregrasp(p, handle, run.q, run.rng, True, cfg.free_base_samples)
    run.samples += cfg.free_base_samples
    if moved.sample is None:
        reason = out.failed_stage if out.sample is None else "no_path"
        reason = max(reason, moved.failed_stage, key=_stage_rank)
        raise _Failed(handle, reason, f"no valid pre-grasp of {handle.hole}: {reason}")
    q_pre = moved.sample.q
    _move_arm(run, p.with_home(run.q), _part(loop, "arm", name="transit: free -> free"), handle)
    base = plan_base(p, run.q, p.with_home(q_pre), run.next_seed())
    if base is None:
        raise _Failed(handle, "no_path", f"no base motion found towards {handle.hole}")
    _add_waypoints(run, base, _part(loop, "base", name="transit: free -> free"))
    _move_arm(run, q_pre, _part(edge, "arm"), handle)
    run.line = moved.sample.approach


def _stage_rank(stage: str) -> int:
    order = ("out_of_reach", "not_visible", "in_collision", "approach_blocked", "no_path")
    return order.index(stage) if stage in order else -1


def _follow_line(run: _Run, line: ApproachLine, part: PlanPart) -> None:
    p, cfg = run.problem, run.problem.config
    knots = along_dense_path(
        line.q, line.tangents, line.s_m, cfg.approach_speed_m_s, cfg.approach_accel_m_s2, p.v_max
    )
    run.segments.append(_Segment(part, knots))
    run.q = line.q[-1].copy()


def _realise(run: _Run, route: tuple[Edge, ...], handle: HandleFrame | None) -> None:
    graph = run.problem.graph
    loop = next((e for e in graph.edges if e.source == e.target == "free"), None)
    for edge in route:
        target = graph.states[edge.target]
        if edge.kind == "approach" and run.line is not None:
            _follow_line(run, run.line, _part(edge, "line"))
        elif edge.kind == "retreat" and run.line is not None:
            _follow_line(run, run.line.reversed(), _part(edge, "line"))
        elif edge.kind == "transit" and target.waypoint == "pregrasp" and handle is not None:
            _reach_pregrasp(run, handle, edge, loop)
        elif edge.kind == "transit" and target.waypoint is None:
            continue  # merged into the next motion (or the final folding)
        else:
            raise PlannerError(f"edge kind {edge.kind!r} to {edge.target!r} not supported yet")


def _assemble(run: _Run) -> PlannedPath:
    times, qs, vs, parts = (
        [np.zeros(1)],
        [run.segments[0].knots.q[:1]],
        [run.segments[0].knots.v[:1]],
        [],
    )
    t0 = 0.0
    for seg in run.segments:
        k = seg.knots
        times.append(t0 + k.times_s[1:])
        qs.append(k.q[1:])
        vs.append(k.v[1:])
        t1 = t0 + float(k.times_s[-1])
        parts.append(
            PlanPart(
                t0,
                t1,
                *(
                    getattr(seg.part, f)
                    for f in ("edge", "kind", "gripper", "handle", "object", "surface", "motion")
                ),
            )
        )
        t0 = t1
    traj = Trajectory(np.concatenate(times), np.vstack(qs), np.vstack(vs))
    stats = PlanStats(run.problem.checker.checks, run.samples)
    return PlannedPath(traj, tuple(parts), run.problem.robot.spec.actuated_joints, stats)


def plan_task(problem: PlanningProblem, seed: int) -> PlanResult:
    """Visit every handle of `problem` in order (approach then retreat), end folded.

    Args:
        problem: The planning problem.
        seed: Seed of every random choice (numpy sampling and OMPL).

    Returns:
        A `PlannedPath`, or a `PlanFailure` naming the first hole that could not be done.
    """
    problem.checker.checks = 0
    run = _Run(problem, seed, np.random.default_rng(seed), problem.q_start.copy())
    graph, state = problem.graph, "free"
    try:
        for handle in problem.handles:
            goal = graph.state_of(frozenset({Grasp(problem.gripper, handle.name)})).name
            _realise(run, graph.route(state, goal), handle)
            state = goal
        _realise(run, graph.route(state, "free"), None)
        last = run.segments[-1].part if run.segments else None
        home = problem.with_home(run.q)
        if not np.array_equal(run.q, home) and problem.handles:
            edge = next(
                e
                for e in graph.edges
                if e.kind == "transit"
                and e.target == "free"
                and e.source != "free"
                and e.grasp is not None
                and e.grasp.handle == problem.handles[-1].name
            )
            _move_arm(run, home, _part(edge, "arm"), problem.handles[-1])
        del last
    except _Failed as failure:
        stats = PlanStats(problem.checker.checks, run.samples)
        return PlanFailure(
            failure.handle.hole, failure.handle.name, failure.reason, failure.detail, stats
        )
    return _assemble(run)
