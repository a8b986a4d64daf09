"""The box-flip search: routes of the constraint graph tried in order, each edge realised.

A route is one hold (one hand: gripper g on handle h carries the box from its start
placement to the goal) or two (regrasp: one hand carries it to an intermediate placement,
sampled between the two in the orientation of one of them, `BoxFlipConfig.regrasp_between`,
and lets go; the other hand takes it from there to the goal). A hold from placement P to Q is
realised as follows, every configuration on both soles with the CoM at the support centroid
(`BoxFlipProblem.balance`):

* grasp: seeds (g's arm and the torso drawn in their limits) projected onto the grasp of h
  at P, with the head looking just out of h (box and gripper tags in view,
  `box_guides.approach_look_point`), until one is collision-free (`BoxFlipConfig.grasp_samples`);
* ``approach`` / ``retreat``: the gripper on the straight line along h's approach axis,
  projected sample by sample (`leaf_path.follow_guide`), the head looking where the grasp
  does (the retreat from Q: at the box centre, where the place left it);
* ``lift``, ``transfer``, ``place``: the box on a sampled path (up by the lift height, up to
  a sampled height with a sampled shift towards the robot, half a turn about the world axis
  that takes P's orientation to Q's in a sampled direction, down above Q, down onto it; when
  P and Q have the same orientation, up, over their middle and down), the gripper following
  it and the head keeping the box in view (its gaze sliding to the box centre during the
  lift);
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
Two-hand routes (both hands holding the box at once: a closed kinematic chain) are not
realised: they fail at once, saying so. Effort is bounded by sample counts, so a seed gives
the same result on every machine.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.box_flip_problem import BoxFlipProblem
from components.planner.box_flip_routes import Hold, Route, box_flip_routes
from components.planner.box_guides import (
    BoxPath,
    Turn,
    along_local_z,
    approach_look_point,
    hand_at,
    look_at_held,
    look_at_point,
    slid,
    translated,
)
from components.planner.collision import CollisionChecker
from components.planner.constraint_graph import Edge
from components.planner.constraints.constraint_set import ConstraintSet
from components.planner.dense_timing import time_dense_path
from components.planner.leaf_path import LeafPath, follow_guide, straight_balanced
from components.planner.projector import project
from components.planner.result import PlanFailure, PlannedPath, PlanPart, PlanResult, PlanStats
from components.planner.time_param import Knots
from components.trajectory import Trajectory

REGRASP_PLACEMENT = "regrasp"  # the name of a regrasp's intermediate placement


class RouteAttempt(NamedTuple):
    """What became of one route: ``ok``, or the first edge that failed and why."""

    route: str
    ok: bool
    reason: str


class BoxFlipSearch(NamedTuple):
    """The plan (or the failure of the last route), every route tried, in order, and the
    placements the plan puts the box at, in order (start, a regrasp's intermediate one, goal;
    empty without a plan)."""

    result: PlanResult
    attempts: tuple[RouteAttempt, ...]
    placements: tuple[npt.NDArray[np.float64], ...] = ()


class _Failed(Exception):
    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


EdgePaths = list[tuple[Edge, npt.NDArray[np.float64]]]


def _checker_key(placement: str, transit: bool) -> str:
    return f"{'transit' if transit else 'on_table'}:{placement}"


@dataclass
class _Run:
    """One route's attempt: its random draws, its paths so far, and the placements (with
    their checkers) it adds to the problem's."""

    problem: BoxFlipProblem
    rng: np.random.Generator
    paths: EdgePaths = field(default_factory=list)
    samples: int = 0
    placements: dict[str, npt.NDArray[np.float64]] = field(default_factory=dict)
    table_checkers: dict[str, CollisionChecker] = field(default_factory=dict)
    checks: int = 0  # made by table checkers that a moved placement has since replaced

    def placement(self, name: str) -> npt.NDArray[np.float64]:
        """`T_world_box` of a placement: the problem's or one this run added."""
        return self.placements[name] if name in self.placements else self.problem.placements[name]

    def table_checker(self, placement: str, transit: bool = False) -> CollisionChecker:
        """The checker of the box lying at `placement` (`transit`: of free motions)."""
        key = _checker_key(placement, transit)
        if key in self.table_checkers:
            return self.table_checkers[key]
        return self.problem.checkers[key]

    def put_box(self, name: str, T_world_box: npt.NDArray[np.float64]) -> None:
        """Add (or move) the placement `name`, with its checkers."""
        for transit in (False, True):
            key = _checker_key(name, transit)
            if key in self.table_checkers:
                self.checks += self.table_checkers[key].checks
            self.table_checkers[key] = self.problem.placement_checkers.at(T_world_box, transit)
        self.placements[name] = T_world_box

    def all_checks(self) -> int:
        return self.checks + sum(c.checks for c in self.table_checkers.values())


Grasped = tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]  # grasp, line to pre-grasp


def _in_world(
    T_world_box: npt.NDArray[np.float64], p_box: npt.ArrayLike
) -> npt.NDArray[np.float64]:
    """A point of the box frame in the world (3,)."""
    return T_world_box[:3, :3] @ np.asarray(p_box, dtype=np.float64) + T_world_box[:3, 3]


def _leaf(out: LeafPath, what: str) -> npt.NDArray[np.float64]:
    if out.path is None:
        raise _Failed(f"{what}: {out.reason} at s = {out.at:.2f}")
    return out.path


def _sample_grasp(run: _Run, gripper: str, handle: str, placement: str) -> Grasped:
    """A balanced grasp of the box lying at `placement` and its line back to the pre-grasp."""
    p = run.problem
    m = p.model
    T0 = run.placement(placement)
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
    checker = run.table_checker(placement)
    for _ in range(p.config.grasp_samples):
        run.samples += 1
        q = p.q_start.copy()
        q[moving] = lo + run.rng.uniform(size=len(moving)) * (hi - lo)
        out = project(cs, q, p.moving_v, p.bounds, p.config.projector)
        if out.converged and checker.is_valid(out.q, "approach"):
            try:
                return out.q, _line(run, out.q, gripper, handle, placement, arriving=True)
            except _Failed:
                continue
    raise _Failed(
        f"grasp at {placement}: no collision-free balanced grasp and approach in "
        f"{p.config.grasp_samples} samples"
    )


def _line(
    run: _Run,
    q: npt.NDArray[np.float64],
    gripper: str,
    handle: str,
    placement: str,
    *,
    arriving: bool,
) -> npt.NDArray[np.float64]:
    """From the grasp at `placement` back to the pre-grasp (the retreat direction). The head
    looks where the approach does when the hand is `arriving` (the line is then reversed),
    else at the box centre (where the place left it)."""
    p = run.problem
    T_box = run.placement(placement)
    T_h = T_box @ p.T_box_handle[handle]
    d = p.config.pregrasp_distance_m
    p_look = _in_world(T_box, approach_look_point(p, handle) if arriving else np.zeros(3))

    def guide(s: float) -> tuple:
        look = (look_at_point(p, p_look),) if p.config.look_at else ()
        return (hand_at(p, gripper, along_local_z(T_h, -d * s)), *look)

    steps = max(1, int(np.ceil(d / p.config.path_step_m)))
    checker = run.table_checker(placement)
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


def _box_poses(run: _Run, frm: str, to: str) -> tuple[list[npt.NDArray[np.float64]], bool]:
    """A sampled box path from placement `frm` to `to` and its turn direction: up off the
    table, over (turning over high above `frm` when the two differ in orientation), down."""
    cfg = run.problem.config
    T0, TG = run.placement(frm), run.placement(to)
    up = np.array([0.0, 0.0, cfg.lift_height_m])
    if abs(Turn.between(T0[:3, :3], TG[:3, :3]).angle_rad) < 1e-6:
        # a plain carry: over the middle, twice the lift height up
        over = translated(slid(T0, TG, 0.5), 2.0 * up)
        return [T0, translated(T0, up), over, translated(TG, up), TG], False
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

    Straight in the joints when that keeps the free motions' margin (the `transit` checker);
    else the hand first backs away from the table along a line (world -x, then up:
    `BoxFlipConfig.home_vias`), with the usual margins, and goes on from there with the free
    motions' one, so it does not sweep past the table's edge: straight in the joints, or, when
    that swings it forward past the edge again (a hand that reached across the body), with
    the elbow folded first.
    """
    p = run.problem
    checker = run.table_checker(placement)
    free = run.table_checker(placement, transit=True)
    out = straight_balanced(p, q, p.q_start, free)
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
        rest = straight_balanced(p, away.path[-1], p.q_start, free)
        if rest.path is None:
            rest = _tucked_home(run, away.path[-1], gripper, free)
        if rest.path is not None:
            return np.vstack([away.path, rest.path[1:]])
    raise _Failed(f"transit {placement}: {out.reason} at s = {out.at:.2f}, and through every via")


def _tucked_home(
    run: _Run, q: npt.NDArray[np.float64], gripper: str, checker: CollisionChecker
) -> LeafPath:
    """From `q`, straight in the joints to `q` with the elbow folded (the hand pulled in to
    the shoulder, `BoxFlipConfig.tucked_elbow_rad`), then straight to the start posture."""
    p = run.problem
    elbow = p.model.joints[p.model.getJointId(f"arm_{gripper}_4_joint")].idx_q
    tucked = q.copy()
    tucked[elbow] = p.config.tucked_elbow_rad
    fold = straight_balanced(p, q, tucked, checker)
    if fold.path is None:
        return fold
    rest = straight_balanced(p, fold.path[-1], p.q_start, checker)
    if rest.path is None:
        return rest
    return LeafPath(np.vstack([fold.path, rest.path[1:]]), "", 1.0)


def _hold_paths(
    run: _Run, hold: Hold, frm: str, to: str, grasped: Grasped, home: bool
) -> EdgePaths:
    """One hand carries the box from placement `frm` to `to`: from the start posture to the
    pre-grasp, the approach, the box path (lift, transfer in and out, place), the retreat and,
    if `home`, back to the start posture."""
    p = run.problem
    (grasp,) = hold.grasps
    g, h = grasp.gripper, grasp.handle
    to_transit, approach, lift, transfer_in = hold.to_hold
    transfer_out, place, retreat, back = hold.from_hold
    q_grasp, pre = grasped
    paths = [(to_transit, _to_home(run, pre[-1], g, frm)[::-1]), (approach, pre[::-1])]
    reason = ""
    for _ in range(p.config.transfer_samples):
        poses, long_way = _box_poses(run, frm, to)
        run.samples += 1
        try:
            pieces = _carry(run, q_grasp, g, h, poses, long_way)
        except _Failed as failure:
            reason = failure.reason
            continue
        over = np.vstack([pieces[1], *(piece[1:] for piece in pieces[2:-2])])
        paths += [(lift, pieces[0]), (transfer_in, over), (transfer_out, pieces[-2]),
                  (place, pieces[-1])]  # fmt: skip
        break
    else:
        raise _Failed(
            f"transfer to {to}: no box path in {p.config.transfer_samples} samples ({reason})"
        )
    away = _line(run, paths[-1][1][-1], g, h, to, arriving=False)
    paths.append((retreat, away))
    if home:
        paths.append((back, _to_home(run, away[-1], g, to)))
    return paths


def _realise_one_hand(run: _Run, route: Route) -> None:
    (hold,) = route.holds
    (grasp,) = hold.grasps
    grasped = _sample_grasp(run, grasp.gripper, grasp.handle, "start")
    run.paths += _hold_paths(run, hold, "start", "goal", grasped, run.problem.config.return_home)


def _intermediate_placement(run: _Run) -> npt.NDArray[np.float64]:
    """A placement between the start and the goal, in the orientation of one of them."""
    p = run.problem
    T0, TG = p.placements["start"], p.placements["goal"]
    u = run.rng.uniform(*p.config.regrasp_between)
    T = (TG if run.rng.integers(2) else T0).copy()
    T[:3, 3] = (1.0 - u) * T0[:3, 3] + u * TG[:3, 3]
    return T


def _realise_regrasp(run: _Run, route: Route) -> None:
    """The first hand carries the box to a sampled intermediate placement and lets go; the
    second takes it from there to the goal."""
    p = run.problem
    first, second = route.holds
    (a,), (b,) = first.grasps, second.grasps
    grasped = _sample_grasp(run, a.gripper, a.handle, "start")
    reason = ""
    for _ in range(p.config.regrasp_samples):
        run.samples += 1
        run.put_box(REGRASP_PLACEMENT, _intermediate_placement(run))
        try:
            paths = _hold_paths(run, first, "start", REGRASP_PLACEMENT, grasped, True)
            regrasped = _sample_grasp(run, b.gripper, b.handle, REGRASP_PLACEMENT)
            paths += _hold_paths(
                run, second, REGRASP_PLACEMENT, "goal", regrasped, p.config.return_home
            )
        except _Failed as failure:
            reason = failure.reason
            continue
        run.paths += paths
        return
    raise _Failed(
        f"no intermediate placement in {p.config.regrasp_samples} samples (last: {reason})"
    )


_REALISE = {"one hand": _realise_one_hand, "regrasp": _realise_regrasp}


def _assemble(problem: BoxFlipProblem, run: _Run, stats: PlanStats) -> PlannedPath:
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
    return PlannedPath(traj, tuple(parts), problem.robot.spec.actuated_joints, stats)


def _checks(problem: BoxFlipProblem, extra: int) -> int:
    """Collision checks of the search: the problem's checkers' and `extra` (the runs' own)."""
    return extra + sum(c.checks for c in problem.checkers.values())


def search_box_flip(problem: BoxFlipProblem, seed: int) -> BoxFlipSearch:
    """Try the graph's routes in order (`box_flip_routes`); the first realised is the plan.

    Args:
        problem: The box-flip problem.
        seed: Seed of every random choice; the same seed gives the same plan.
    """
    for checker in problem.checkers.values():
        checker.checks = 0
    attempts: list[RouteAttempt] = []
    samples, extra_checks = 0, 0
    for index, route in enumerate(box_flip_routes(problem.graph)):
        run = _Run(problem, np.random.default_rng([seed, index]))
        try:
            realise = _REALISE.get(route.family)
            if realise is None:
                raise _Failed("two-hand motions (closed kinematic chain) are not realised yet")
            realise(run, route)
        except _Failed as failure:
            attempts.append(RouteAttempt(route.name, False, failure.reason))
            samples += run.samples
            extra_checks += run.all_checks()
            continue
        attempts.append(RouteAttempt(route.name, True, "ok"))
        placements = (problem.placements["start"], *run.placements.values(),
                      problem.placements["goal"])  # fmt: skip
        stats = PlanStats(_checks(problem, extra_checks + run.all_checks()), samples + run.samples)
        return BoxFlipSearch(_assemble(problem, run, stats), tuple(attempts), placements)
    checks = _checks(problem, extra_checks)
    detail = "; ".join(f"{a.route}: {a.reason}" for a in attempts)
    failure = PlanFailure(problem.box_object, "", "no_path", detail, PlanStats(checks, samples))
    return BoxFlipSearch(failure, tuple(attempts))


def plan_box_flip(problem: BoxFlipProblem, seed: int) -> PlanResult:
    """`search_box_flip`'s result only (the planner's usual return type)."""
    return search_box_flip(problem, seed).result
