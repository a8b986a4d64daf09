"""OMPL inside a leaf: RRT-Connect for the arm (base fixed), Reeds–Shepp for the base.

The base tries the direct Reeds–Shepp curve before RRT-Connect; the arm's cheaper
attempts (straight segment, via postures) are in `arm_motion.py`.

Deterministic: `ompl.util.RNG.setSeed` is called before each planner is made (checked: the
same seed gives the same path bit for bit, also within one process), the planners are
single-threaded and stop on a count of validity checks, never on time.

Tiago's base is a differential drive: it can follow any Reeds–Shepp path (bounded
curvature, cusps are stops and reversals). A small turning radius lets the base nearly turn
in place. The path is cut into its straight and circular pieces; each piece is one constant
body twist (vy = 0) between two knots.
"""

from __future__ import annotations

from typing import cast

import numpy as np
import numpy.typing as npt
import pinocchio as pin
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from components.planner.problem import PlanningProblem

ou.setLogLevel(ou.LOG_NONE)  # also silences the "seed changed" notice of repeated setSeed


# OMPL's stubs type every state as the base `State`; these name the concrete state type
# that a RealVectorStateSpace or an SE(2) space (Reeds–Shepp) hands out.
def _vector(state: ob.State) -> ob.RealVectorStateType:
    return cast("ob.RealVectorStateType", state)


def _se2(state: ob.State) -> ob.SE2StateType:
    return cast("ob.SE2StateType", state)


class _Counter:
    def __init__(self) -> None:
        self.n = 0


def _solve(ss: og.SimpleSetup, counter: _Counter, budget: int, simplify: int) -> bool:
    status = ss.solve(ob.PlannerTerminationCondition(lambda: counter.n > budget))
    if str(status) != "Exact solution":
        return False
    limit = counter.n + simplify
    ss.simplifySolution(ob.PlannerTerminationCondition(lambda: counter.n > limit))
    return True


def rrt_arm(
    problem: PlanningProblem,
    q_from: npt.NDArray[np.float64],
    q_to: npt.NDArray[np.float64],
    seed: int,
) -> npt.NDArray[np.float64] | None:
    """Collision-free arm path (base fixed) from `q_from` to `q_to`, as waypoints (n, nq).

    RRT-Connect in the space of the actuated joints, then OMPL's simplifier, each bounded
    by a count of validity checks. None when the effort bound is reached.
    """
    cfg = problem.config
    idx = problem.arm_q
    lo, hi = problem.model.lowerPositionLimit[idx], problem.model.upperPositionLimit[idx]
    space = ob.RealVectorStateSpace(len(idx))
    bounds = ob.RealVectorBounds(len(idx))
    for i, (a, b) in enumerate(zip(lo, hi, strict=True)):
        bounds.setLow(i, float(a))
        bounds.setHigh(i, float(b))
    space.setBounds(bounds)
    space.setLongestValidSegmentFraction(
        problem.config.arm_resolution_rad / space.getMaximumExtent()
    )
    counter, base_q = _Counter(), q_from.copy()

    def valid(state: ob.State) -> bool:
        counter.n += 1
        q = base_q.copy()
        q[idx] = [_vector(state)[i] for i in range(len(idx))]
        return problem.checker.is_valid(q, "arm")

    ou.RNG.setSeed(seed)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(valid)
    start, goal = _vector(space.allocState()), _vector(space.allocState())
    for i, k in enumerate(idx):
        start[i], goal[i] = float(q_from[k]), float(q_to[k])
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
    if not _solve(ss, counter, cfg.max_motion_checks, cfg.max_simplify_checks):
        return None
    path = ss.getSolutionPath()
    out = np.repeat(q_from[None], path.getStateCount(), axis=0)
    for n in range(path.getStateCount()):
        out[n, idx] = [_vector(path.getState(n))[i] for i in range(len(idx))]
    out[0], out[-1] = q_from, q_to
    return out


def _base_q(
    problem: PlanningProblem, template: npt.NDArray[np.float64], x: float, y: float, yaw: float
) -> npt.NDArray[np.float64]:
    q = template.copy()
    q[:4] = (x, y, np.cos(yaw), np.sin(yaw))
    return q


def plan_base(
    problem: PlanningProblem,
    q_from: npt.NDArray[np.float64],
    q_to: npt.NDArray[np.float64],
    seed: int,
) -> npt.NDArray[np.float64] | None:
    """Base motion (arm as in `q_from`) on Reeds–Shepp curves, as piece endpoints (n, nq)."""
    cfg = problem.config
    space = ob.ReedsSheppStateSpace(cfg.turning_radius_m)
    xs = [q_from[0], q_to[0]]
    ys = [q_from[1], q_to[1]]
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, min(xs) - 1.5)
    bounds.setHigh(0, max(xs) + 1.5)
    bounds.setLow(1, min(ys) - 1.5)
    bounds.setHigh(1, max(ys) + 1.5)
    space.setBounds(bounds)
    space.setLongestValidSegmentFraction(cfg.base_resolution_m / space.getMaximumExtent())
    counter = _Counter()

    def valid(state: ob.State) -> bool:
        counter.n += 1
        se2 = _se2(state)
        q = _base_q(problem, q_from, se2.getX(), se2.getY(), se2.getYaw())
        return problem.checker.is_valid(q, "base")

    ou.RNG.setSeed(seed)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(valid)
    start, goal = space.allocState(), space.allocState()
    for st, q in ((_se2(start), q_from), (_se2(goal), q_to)):
        st.setX(float(q[0]))
        st.setY(float(q[1]))
        st.setYaw(float(np.arctan2(q[3], q[2])))
    ss.setStartAndGoalStates(start, goal)
    si = ss.getSpaceInformation()
    ss.setPlanner(og.RRTConnect(si))
    ss.setup()
    if si.checkMotion(start, goal):  # the direct Reeds–Shepp curve
        path = og.PathGeometric(si, start, goal)
    elif _solve(ss, counter, cfg.max_motion_checks, cfg.max_simplify_checks):
        path = ss.getSolutionPath()
    else:
        return None
    length = sum(
        space.distance(path.getState(i), path.getState(i + 1))
        for i in range(path.getStateCount() - 1)
    )
    path.interpolate(max(2, int(np.ceil(length / 0.01)) + 1))
    dense = np.array(
        [
            _base_q(problem, q_from, s.getX(), s.getY(), s.getYaw())
            for s in (_se2(path.getState(i)) for i in range(path.getStateCount()))
        ]
    )
    dense[0], dense[-1] = q_from, _base_q(problem, q_from, *_xyyaw(q_to))
    return _pieces(problem, dense)


def _xyyaw(q: npt.NDArray[np.float64]) -> tuple[float, float, float]:
    return float(q[0]), float(q[1]), float(np.arctan2(q[3], q[2]))


def _pieces(problem: PlanningProblem, dense: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Endpoints of the straight / circular pieces of a densely sampled Reeds–Shepp path."""
    rho = problem.config.turning_radius_m
    keep, signature, turned = [0], None, 0.0
    for k in range(len(dense) - 1):
        vx, _, wz = pin.difference(problem.model, dense[k], dense[k + 1])[:3]
        if abs(vx) < 1e-9 and abs(wz) < 1e-9:
            continue
        sig = (int(np.sign(vx)), int(np.round(wz * rho / max(abs(vx), 1e-9))))
        if signature is not None and (sig != signature or turned > np.pi / 2):
            keep.append(k)
            turned = 0.0
        signature, turned = sig, turned + abs(wz)
    keep.append(len(dense) - 1)
    return dense[sorted(set(keep))]
