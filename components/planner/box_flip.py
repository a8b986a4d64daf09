"""The box-flip search: routes of the constraint graph tried in order, each edge realised.

For a one-hand route (gripper g on handle h) the edges are realised as follows, every
configuration on both soles with the CoM at the support centroid (`BoxFlipProblem.balance`):

* grasp: seeds (g's arm and the torso drawn in their limits) projected onto the grasp of h
  at the box's start placement, with the head looking just out of h (box and gripper tags
  in view, `box_guides.approach_look_point`), until one is collision-free
  (`BoxFlipConfig.grasp_samples`);
* ``approach`` / ``retreat``: the gripper on the straight line along h's approach axis,
  projected sample by sample (`leaf_path.follow_guide`), the head looking where the grasp
  does (the retreat from the goal: at the box centre, where the place left it);
* ``lift``, ``transfer``, ``place``: the box on a sampled path (up by the lift height, up to
  a sampled height with a sampled shift towards the robot, half a turn about the world axis
  that takes the start placement to the goal in a sampled direction, down above the goal,
  down onto it), the gripper following it and the head keeping the box in view (its gaze
  sliding to the box centre during the lift);
* ``transit``: straight joint motions with the root and legs re-projected onto balance;
  when that sweeps the hand through the table, the hand first backs away from it along a
  line (`BoxFlipConfig.home_vias`).

Path samples are projected from the previous one with a slight null-space pull towards the
start posture (`BoxFlipConfig.projector`), which keeps the continuation off the joint
limits over the half turn (grasp samples, projected from random seeds, take no pull). The
half turn still ends with the wrist at its bound; the place, where the controller servoes the
box on the table, keeps the arm and torso joints `BoxFlipConfig.servo_margin_rad` inside their
limits (`BoxFlipProblem.servo_bounds`): the transfer down to the pre-placement tightens the
bounds to those along its length, both pulling towards the joints' mid-range.

The first route whose every edge is realised is the plan; each route that fails says why.
Effort is bounded by sample counts, so a seed gives the same result on every machine.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.box_flip_problem import BoxFlipProblem
from components.planner.box_flip_routes import Route, box_flip_routes
from components.planner.box_guides import (
    BoxPath,
    along_local_z,
    approach_look_point,
    hand_at,
    look_at_held,
    look_at_point,
    slid,
    translated,
)
from components.planner.constraint_graph import Edge
from components.planner.constraints.constraint_set import ConstraintSet
from components.planner.dense_timing import time_dense_path
from components.planner.leaf_path import LeafPath, follow_guide, straight_balanced
from components.planner.projector import project
from components.planner.result import PlanFailure, PlannedPath, PlanPart, PlanResult, PlanStats
from components.planner.time_param import Knots
from components.trajectory import Trajectory


class RouteAttempt(NamedTuple):
    """What became of one route: ``ok``, or the first edge that failed and why."""

    route: str
    ok: bool
    reason: str


class BoxFlipSearch(NamedTuple):
    """The plan (or the failure of the last route) and every route tried, in order."""

    result: PlanResult
    attempts: tuple[RouteAttempt, ...]


class _Failed(Exception):
    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


@dataclass
class _Run:
    problem: BoxFlipProblem
    rng: np.random.Generator
    paths: list[tuple[Edge, npt.NDArray[np.float64]]] = field(default_factory=list)
    samples: int = 0


def _in_world(
    T_world_box: npt.NDArray[np.float64], p_box: npt.ArrayLike
) -> npt.NDArray[np.float64]:
    """A point of the box frame in the world (3,)."""
    return T_world_box[:3, :3] @ np.asarray(p_box, dtype=np.float64) + T_world_box[:3, 3]


def _leaf(out: LeafPath, what: str) -> npt.NDArray[np.float64]:
    if out.path is None:
        raise _Failed(f"{what}: {out.reason} at s = {out.at:.2f}")
    return out.path


def _sample_grasp(
    run: _Run, gripper: str, handle: str
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """A balanced grasp at the start placement and its line back to the pre-grasp."""
    p = run.problem
    m = p.model
    T0 = p.placements["start"]
    moving = [
        m.joints[j].idx_q
        for j in range(2, m.njoints)
        if m.names[j].startswith((f"arm_{gripper}", "torso"))
    ]
    lo, hi = m.lowerPositionLimit[moving], m.upperPositionLimit[moving]
    cons = [*p.balance, hand_at(p, gripper, T0 @ p.T_box_handle[handle])]
    if p.config.look_at:
        cons.append(look_at_point(p, _in_world(T0, approach_look_point(p, handle))))
    cs = ConstraintSet(m, tuple(cons))
    checker = p.checkers["on_table:start"]
    for _ in range(p.config.grasp_samples):
        run.samples += 1
        q = p.q_start.copy()
        q[moving] = lo + run.rng.uniform(size=len(moving)) * (hi - lo)
        out = project(cs, q, p.moving_v, p.bounds, p.config.projector)
        if out.converged and checker.is_valid(out.q, "approach"):
            try:
                return out.q, _line(run, out.q, gripper, handle, "start")
            except _Failed:
                continue
    raise _Failed(
        f"grasp: no collision-free balanced grasp and approach in {p.config.grasp_samples} samples"
    )


def _line(
    run: _Run, q: npt.NDArray[np.float64], gripper: str, handle: str, placement: str
) -> npt.NDArray[np.float64]:
    """From the grasp at `placement` back to the pre-grasp (the retreat direction). The head
    looks where the approach does at the start, at the box centre (where the place left it)
    at the goal."""
    p = run.problem
    T_box = p.placements[placement]
    T_h = T_box @ p.T_box_handle[handle]
    d = p.config.pregrasp_distance_m
    p_box = approach_look_point(p, handle) if placement == "start" else np.zeros(3)
    p_look = _in_world(T_box, p_box)

    def guide(s: float) -> tuple:
        look = (look_at_point(p, p_look),) if p.config.look_at else ()
        return (hand_at(p, gripper, along_local_z(T_h, -d * s)), *look)

    steps = max(1, int(np.ceil(d / p.config.path_step_m)))
    checker = p.checkers[f"on_table:{placement}"]
    return _leaf(follow_guide(p, q, guide, steps, checker, "approach"), f"retreat from {placement}")


def _carry(
    run: _Run, q: npt.NDArray[np.float64], gripper: str, handle: str, poses: list, long_way: bool
) -> list[npt.NDArray[np.float64]]:
    """The held box through `poses` (piece by piece); one path per piece.

    The last piece (the place, servoed) keeps the problem's servo bounds; the one before it
    (down to the pre-placement) tightens the bounds to them along its length. Both pull
    towards the servo posture (the servo joints mid-range), away from every limit.
    """
    p = run.problem
    checker = p.checkers[f"held:{gripper}:{handle}"]
    out = []
    last = len(poses) - 2
    for i in range(len(poses) - 1):
        bp = BoxPath.through(poses[i : i + 2], [long_way])
        on_table = i in (0, last)  # lift and place: the box touches the table
        bounds = p.servo_bounds if i == last else p.bounds
        end_bounds = p.servo_bounds if i == last - 1 else None
        posture = p.servo_posture if i >= last - 1 else None

        def guide(s: float, bp: BoxPath = bp, first: bool = i == 0) -> tuple:
            # the head follows the box all the way (switching the look-at on would jump); on
            # the lift its gaze slides from the approach's point to the box centre
            p_box = (1.0 - s) * approach_look_point(p, handle) if first else np.zeros(3)
            look = (look_at_held(p, gripper, handle, p_box),) if p.config.look_at else ()
            return (hand_at(p, gripper, bp.at(s) @ p.T_box_handle[handle]), *look)

        steps = bp.steps(p.config.path_step_m, p.config.path_step_rad)
        mode = "approach" if on_table else "arm"
        leaf = follow_guide(
            p, q, guide, steps, checker, mode, bounds=bounds, end_bounds=end_bounds, posture=posture
        )
        path = _leaf(leaf, f"box path piece {i}")
        out.append(path)
        q = path[-1]
    return out


def _box_poses(run: _Run) -> tuple[list[npt.NDArray[np.float64]], bool]:
    p, cfg = run.problem, run.problem.config
    T0, TG = p.placements["start"], p.placements["goal"]
    up = np.array([0.0, 0.0, cfg.lift_height_m])
    height = run.rng.uniform(*cfg.flip_height_m)
    shift = run.rng.uniform(*cfg.flip_shift_m)
    A = translated(T0, (shift, 0.0, height))
    B = A.copy()
    B[:3, :3] = TG[:3, :3]
    return [T0, translated(T0, up), A, B, translated(TG, up), TG], bool(run.rng.integers(2))


def _to_home(
    run: _Run, q: npt.NDArray[np.float64], gripper: str, placement: str
) -> npt.NDArray[np.float64]:
    """A free motion from a pre-grasp `q` to the start posture (reversed: from it).

    Straight in the joints when that is free; else the hand first backs away from the
    table along a line (world -x, then up: `BoxFlipConfig.home_vias`) and goes straight
    from there, so it does not sweep through the table's edge.
    """
    p = run.problem
    checker = p.checkers[f"on_table:{placement}"]
    out = straight_balanced(p, q, p.q_start, checker)
    if out.path is not None:
        return out.path
    data = p.model.createData()
    pin.framesForwardKinematics(p.model, data, q)
    T_hand = data.oMf[p.gripper_frames[gripper]].homogeneous
    for back, up in p.config.home_vias:
        run.samples += 1
        target = translated(T_hand, (-back, 0.0, up))

        def guide(s: float, target: npt.NDArray[np.float64] = target) -> tuple:
            return (hand_at(p, gripper, slid(T_hand, target, s)),)

        steps = max(1, int(np.ceil(np.hypot(back, up) / p.config.path_step_m)))
        away = follow_guide(p, q, guide, steps, checker, "arm")
        if away.path is None:
            continue
        rest = straight_balanced(p, away.path[-1], p.q_start, checker)
        if rest.path is not None:
            return np.vstack([away.path, rest.path[1:]])
    raise _Failed(f"transit {placement}: {out.reason} at s = {out.at:.2f}, and through every via")


def _realise_one_hand(run: _Run, route: Route) -> None:
    p = run.problem
    (grasp,) = route.grasps
    g, h = grasp.gripper, grasp.handle
    to_transit, approach, lift, transfer_in = route.to_hold
    transfer_out, place, retreat, back = route.from_hold
    q_grasp, pre = _sample_grasp(run, g, h)
    run.paths.append((to_transit, _to_home(run, pre[-1], g, "start")[::-1]))
    run.paths.append((approach, pre[::-1]))
    reason = ""
    for _ in range(p.config.transfer_samples):
        poses, long_way = _box_poses(run)
        run.samples += 1
        try:
            pieces = _carry(run, q_grasp, g, h, poses, long_way)
        except _Failed as failure:
            reason = failure.reason
            continue
        run.paths.append((lift, pieces[0]))
        run.paths.append((transfer_in, np.vstack([pieces[1], pieces[2][1:]])))
        run.paths.append((transfer_out, pieces[3]))
        run.paths.append((place, pieces[4]))
        break
    else:
        raise _Failed(f"transfer: no box path in {p.config.transfer_samples} samples ({reason})")
    away = _line(run, run.paths[-1][1][-1], g, h, "goal")
    run.paths.append((retreat, away))
    if p.config.return_home:
        run.paths.append((back, _to_home(run, away[-1], g, "goal")))


def _assemble(problem: BoxFlipProblem, run: _Run) -> PlannedPath:
    cfg = problem.config
    times, qs, vs, parts, t0 = [np.zeros(1)], [], [], [], 0.0
    for edge, path in run.paths:
        knots: Knots | None = time_dense_path(
            problem.model, path, problem.v_max, cfg.path_speed, cfg.path_accel
        )
        if knots is None:
            continue
        if not qs:
            qs, vs = [knots.q[:1]], [knots.v[:1]]
        times.append(t0 + knots.times_s[1:])
        qs.append(knots.q[1:])
        vs.append(knots.v[1:])
        t1 = t0 + float(knots.times_s[-1])
        grasp = edge.grasp
        motion = "line" if edge.kind in ("approach", "retreat", "lift", "place") else "arm"
        parts.append(PlanPart(t0, t1, edge.name, edge.kind, grasp.gripper if grasp else "",
                              grasp.handle if grasp else "", edge.object or "",
                              edge.surface or "", motion))  # fmt: skip
        t0 = t1
    traj = Trajectory(np.concatenate(times), np.vstack(qs), np.vstack(vs))
    checks = sum(c.checks for c in problem.checkers.values())
    return PlannedPath(traj, tuple(parts), problem.robot.spec.actuated_joints,
                       PlanStats(checks, run.samples))  # fmt: skip


def search_box_flip(problem: BoxFlipProblem, seed: int) -> BoxFlipSearch:
    """Try the graph's routes in order (`box_flip_routes`); the first realised is the plan.

    Args:
        problem: The box-flip problem.
        seed: Seed of every random choice; the same seed gives the same plan.
    """
    for checker in problem.checkers.values():
        checker.checks = 0
    attempts: list[RouteAttempt] = []
    samples = 0
    for index, route in enumerate(box_flip_routes(problem.graph)):
        run = _Run(problem, np.random.default_rng([seed, index]))
        try:
            if len(route.grasps) != 1:
                raise _Failed("two-hand motions (closed kinematic chain) are not realised yet")
            _realise_one_hand(run, route)
        except _Failed as failure:
            attempts.append(RouteAttempt(route.name, False, failure.reason))
            samples += run.samples
            continue
        attempts.append(RouteAttempt(route.name, True, "ok"))
        return BoxFlipSearch(_assemble(problem, run), tuple(attempts))
    checks = sum(c.checks for c in problem.checkers.values())
    detail = "; ".join(f"{a.route}: {a.reason}" for a in attempts)
    failure = PlanFailure(problem.box_object, "", "no_path", detail, PlanStats(checks, samples))
    return BoxFlipSearch(failure, tuple(attempts))


def plan_box_flip(problem: BoxFlipProblem, seed: int) -> PlanResult:
    """`search_box_flip`'s result only (the planner's usual return type)."""
    return search_box_flip(problem, seed).result
